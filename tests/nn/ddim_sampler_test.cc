// The diffusion policy's schedule and DDIM sampler (common/nn/ddim_sampler.h).
#include "common/nn/ddim_sampler.h"

#include <gtest/gtest.h>

namespace prism {
namespace {

TEST(Ddim, SquaredCosineScheduleMatchesHandComputedValues) {
  // abar(t) = cos(((t/100) + 0.008) / 1.008 * pi / 2)^2, betas clipped at 0.999, cumulative products
  // (values computed separately in Python's math module).
  const std::vector<double> ac = SquaredCosineAlphasCumprod(100);
  ASSERT_EQ(ac.size(), 100u);
  EXPECT_NEAR(ac[0], 0.9993687184016583, 1e-12);
  EXPECT_NEAR(ac[50], 0.4782646329454781, 1e-12);
  EXPECT_NEAR(ac[99], 2.4285722793500615e-07, 1e-15);
  for (size_t t = 1; t < ac.size(); ++t) EXPECT_LT(ac[t], ac[t - 1]);
  EXPECT_EQ(DdimTimesteps(100, 10), (std::vector<int>{90, 80, 70, 60, 50, 40, 30, 20, 10, 0}));
}

TEST(Ddim, OneStepWithTheTrueNoiseRecoversTheCleanChunk) {
  const std::vector<double> ac = SquaredCosineAlphasCumprod(100);
  Eigen::MatrixXf x0(2, 4), eps(2, 4);
  x0 << 0.5f, -0.2f, 0.9f, 0.0f, -0.7f, 0.3f, 0.1f, -0.95f;
  eps << 1.0f, -0.5f, 0.2f, 2.0f, -1.2f, 0.4f, 0.0f, 0.7f;
  const int t = 70;
  Eigen::MatrixXf x = static_cast<float>(std::sqrt(ac[t])) * x0 + static_cast<float>(std::sqrt(1 - ac[t])) * eps;
  Eigen::MatrixXf to_end = x;
  DdimStep(ac, t, -1, eps, &to_end);  // a_prev = 1: the clean chunk
  EXPECT_LT((to_end - x0).cwiseAbs().maxCoeff(), 1e-5f);
  DdimStep(ac, t, 40, eps, &x);  // to t = 40 on the same noise: the forward process at 40
  const Eigen::MatrixXf want = static_cast<float>(std::sqrt(ac[40])) * x0 + static_cast<float>(std::sqrt(1 - ac[40])) * eps;
  EXPECT_LT((x - want).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(Ddim, SamplesAreSeededClippedAndNeedMatchingSteps) {
  ConditionalUnet1DConfig c;
  c.action_dim = 2;
  c.horizon = 8;
  c.cond_dim = 4;
  c.step_embed = 8;
  c.down_dims = {8, 16};
  c.kernel = 3;
  c.groups = 4;
  auto m = ConditionalUnet1D::Random(c, 3);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const Eigen::VectorXf cond = Eigen::VectorXf::LinSpaced(4, -1, 1);
  Eigen::MatrixXf a, b, other;
  ASSERT_TRUE(DdimSample(*m, cond, 100, 10, 7, &a).ok());
  ASSERT_TRUE(DdimSample(*m, cond, 100, 10, 7, &b).ok());
  ASSERT_TRUE(DdimSample(*m, cond, 100, 10, 8, &other).ok());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, other);
  EXPECT_EQ(a.rows(), 2);
  EXPECT_EQ(a.cols(), 8);
  EXPECT_LE(a.cwiseAbs().maxCoeff(), 1.0f + 1e-6f);  // the last step returns the clipped x0
  EXPECT_FALSE(DdimSample(*m, cond, 100, 7, 7, &a).ok());
}

}  // namespace
}  // namespace prism
