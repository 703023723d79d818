#include "common/planning/prior_fusion.h"

#include <gtest/gtest.h>

namespace prism {
namespace {

DiagonalGaussian G(std::vector<float> mean, std::vector<float> std) {
  DiagonalGaussian g;
  g.mean = Eigen::Map<Eigen::VectorXf>(mean.data(), mean.size());
  g.stddev = Eigen::Map<Eigen::VectorXf>(std.data(), std.size());
  return g;
}

TEST(PriorFusion, HandComputedExample) {
  // sigma_pi = 1, sigma_p = 0.5, s = 1: tau = 1 + 4 = 5, var = 0.2, mu = 0.2 * (4 * mu_p) = 0.8 mu_p.
  DiagonalGaussian out;
  FuseProductOfGaussians(G({0, 0}, {1, 1}), G({1.0f, -2.0f}, {0.5f, 0.5f}), 1.0f, 0.05f, &out);
  EXPECT_NEAR(out.mean[0], 0.8, 1e-6);
  EXPECT_NEAR(out.mean[1], -1.6, 1e-6);
  EXPECT_NEAR(out.stddev[0], std::sqrt(0.2), 1e-6);
  // s scales the prior's std: s = 2 makes s*sigma_p = 1, equal to sigma_pi.
  FuseProductOfGaussians(G({0}, {1}), G({1.0f}, {0.5f}), 2.0f, 0.05f, &out);
  EXPECT_NEAR(out.mean[0], 0.5, 1e-6);
  EXPECT_NEAR(out.stddev[0] * out.stddev[0], 0.5, 1e-6);
}

TEST(PriorFusion, EqualVariancesHalveTheVarianceAndAverageTheMeans) {
  DiagonalGaussian out;
  FuseProductOfGaussians(G({0.4f, 0}, {0.8f, 2.0f}), G({1.0f, 3.0f}, {0.8f, 2.0f}), 1.0f, 0.05f, &out);
  EXPECT_NEAR(out.stddev[0] * out.stddev[0], 0.64 / 2, 1e-6);
  EXPECT_NEAR(out.stddev[1] * out.stddev[1], 4.0 / 2, 1e-5);
  EXPECT_NEAR(out.mean[0], 0.7, 1e-6);
  EXPECT_NEAR(out.mean[1], 1.5, 1e-6);
}

TEST(PriorFusion, LargeScaleRecoversThePlannerDefault) {
  DiagonalGaussian out;
  FuseProductOfGaussians(G({0, 0}, {1, 1}), G({2.0f, -3.0f}, {0.1f, 0.3f}), 1e6f, 0.05f, &out);
  EXPECT_NEAR(out.mean[0], 0.0, 1e-6);
  EXPECT_NEAR(out.mean[1], 0.0, 1e-6);
  EXPECT_NEAR(out.stddev[0], 1.0, 1e-6);
  EXPECT_NEAR(out.stddev[1], 1.0, 1e-6);
}

TEST(PriorFusion, ConfidentPriorGivesItsMeanWithTheFloor) {
  DiagonalGaussian out;
  FuseProductOfGaussians(G({0}, {1}), G({0.7f}, {1e-4f}), 1.0f, 0.05f, &out);
  EXPECT_NEAR(out.mean[0], 0.7, 1e-6);
  EXPECT_FLOAT_EQ(out.stddev[0], 0.05f);  // sqrt(var) ~ 1e-4 is clamped up
  FuseProductOfGaussians(G({0}, {1}), G({0.7f}, {1e-4f}), 1.0f, 0.2f, &out);
  EXPECT_FLOAT_EQ(out.stddev[0], 0.2f);
}

TEST(InitialDistribution, ModesFollowTheProtocol) {
  PlannerConfig c;
  c.sigma_pi = 0.9f;
  const DiagonalGaussian prior = G({0.5f, -0.5f}, {0.3f, 2.0f});
  DiagonalGaussian none, warm, pog, direct;
  ASSERT_TRUE(InitialDistribution(InitMode::kNone, c, 2, nullptr, &none).ok());
  EXPECT_EQ(none.mean, Eigen::VectorXf::Zero(2));
  EXPECT_EQ(none.stddev, Eigen::VectorXf::Constant(2, 0.9f));
  ASSERT_TRUE(InitialDistribution(InitMode::kWarmStart, c, 2, &prior, &warm).ok());
  EXPECT_EQ(warm.mean, prior.mean);      // the prior's mean ...
  EXPECT_EQ(warm.stddev, none.stddev);   // ... with the planner's std: only the mean differs
  ASSERT_TRUE(InitialDistribution(InitMode::kPog, c, 2, &prior, &pog).ok());
  FuseProductOfGaussians(none, prior, c.prior_scale, c.sigma_floor, &direct);
  EXPECT_EQ(pog.mean, direct.mean);
  EXPECT_EQ(pog.stddev, direct.stddev);
}

TEST(InitialDistribution, PriorModesNeedAMatchingPrior) {
  PlannerConfig c;
  DiagonalGaussian out;
  EXPECT_EQ(InitialDistribution(InitMode::kPog, c, 2, nullptr, &out).code(), StatusCode::kFailedPrecondition);
  const DiagonalGaussian prior = G({0.5f}, {0.3f});
  EXPECT_EQ(InitialDistribution(InitMode::kWarmStart, c, 2, &prior, &out).code(), StatusCode::kInvalidArgument);
}

TEST(InitialDistribution, ADefaultMeanIsMuPiInEveryMode) {
  // The reference's warm start across plan calls sets mu_pi; none uses it as the mean, pog fuses it,
  // warm_start replaces it with mu_p; sigma is the method's either way.
  PlannerConfig c;
  const int n = 4;
  Eigen::VectorXf mu_pi(n);
  mu_pi << 0.5f, -1.0f, 0.0f, 2.0f;
  DiagonalGaussian prior{Eigen::VectorXf::Constant(n, 1.0f), Eigen::VectorXf::Constant(n, 1.0f)};
  DiagonalGaussian out;
  ASSERT_TRUE(InitialDistribution(InitMode::kNone, c, n, nullptr, &out, &mu_pi).ok());
  EXPECT_EQ(out.mean, mu_pi);
  EXPECT_EQ(out.stddev, Eigen::VectorXf::Constant(n, c.sigma_pi));
  ASSERT_TRUE(InitialDistribution(InitMode::kPog, c, n, &prior, &out, &mu_pi).ok());
  // Equal variances (sigma_pi = sigma_p = 1, s = 1): the fused mean is the average.
  EXPECT_TRUE(out.mean.isApprox((mu_pi.array() + 1.0f).matrix() / 2.0f)) << out.mean.transpose();
  ASSERT_TRUE(InitialDistribution(InitMode::kWarmStart, c, n, &prior, &out, &mu_pi).ok());
  EXPECT_EQ(out.mean, prior.mean);
  Eigen::VectorXf wrong(3);
  EXPECT_FALSE(InitialDistribution(InitMode::kNone, c, n, nullptr, &out, &wrong).ok());
}

}  // namespace
}  // namespace prism
