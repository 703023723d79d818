// The Diffusion Policy's UNet1D in Eigen (common/nn/conditional_unet1d.h): the PyTorch module's parameter
// names and count, shapes, determinism, and that the step and the condition reach the output. Parity with
// the PyTorch module itself is tests/train's (issue 13).
#include "common/nn/conditional_unet1d.h"

#include <gtest/gtest.h>

#include <set>

namespace prism {
namespace {

ConditionalUnet1DConfig Small() {
  ConditionalUnet1DConfig c;
  c.action_dim = 2;
  c.horizon = 8;
  c.cond_dim = 6;
  c.step_embed = 8;
  c.down_dims = {8, 16, 16};
  c.kernel = 3;
  c.groups = 4;
  return c;
}

// Parameters of DP's ConditionalResidualBlock1D(in, out, cond, k), counted from its definition.
int64_t ResParams(int64_t in, int64_t out, int64_t cond, int64_t k) {
  const int64_t conv0 = out * in * k + out, conv1 = out * out * k + out, norms = 4 * out;
  const int64_t film = cond * 2 * out + 2 * out, residual = in != out ? out * in + out : 0;
  return conv0 + conv1 + norms + film + residual;
}

TEST(ConditionalUnet1D, ParameterNamesAndCountFollowTheModule) {
  auto m = ConditionalUnet1D::Random(Small(), 1);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const std::vector<ParamRef> params = m->Params();
  std::set<std::string> names;
  for (const ParamRef& p : params) EXPECT_TRUE(names.insert(p.name).second) << "duplicate " << p.name;
  for (const char* n : {"diffusion_step_encoder.1.weight", "down_modules.0.0.blocks.0.block.0.weight",
                        "down_modules.0.0.blocks.0.block.1.weight", "down_modules.0.0.cond_encoder.1.weight",
                        "down_modules.0.0.residual_conv.weight", "down_modules.0.2.conv.weight",
                        "mid_modules.1.blocks.1.block.0.bias", "up_modules.0.0.residual_conv.weight",
                        "up_modules.1.2.conv.weight", "final_conv.0.block.1.bias", "final_conv.1.weight"})
    EXPECT_EQ(names.count(n), 1u) << n;
  EXPECT_EQ(names.count("down_modules.2.2.conv.weight"), 0u);      // no downsampling at the last level
  EXPECT_EQ(names.count("down_modules.1.1.residual_conv.weight"), 0u);  // in == out: identity
  // The count from the module's definition: step encoder, 3 down levels, mid, 2 up levels, final.
  const int64_t e = 8, g = e + 6, k = 3;
  int64_t want = (e * 4 * e + 4 * e) + (4 * e * e + e);
  want += ResParams(2, 8, g, k) + ResParams(8, 8, g, k) + (8 * 8 * 3 + 8);
  want += ResParams(8, 16, g, k) + ResParams(16, 16, g, k) + (16 * 16 * 3 + 16);
  want += ResParams(16, 16, g, k) + ResParams(16, 16, g, k);
  want += 2 * ResParams(16, 16, g, k);
  want += ResParams(32, 16, g, k) + ResParams(16, 16, g, k) + (16 * 16 * 4 + 16);
  want += ResParams(32, 8, g, k) + ResParams(8, 8, g, k) + (8 * 8 * 4 + 8);
  want += (8 * 8 * 3 + 8) + 2 * 8 + (2 * 8 + 2);
  EXPECT_EQ(m->num_params(), want);
}

TEST(ConditionalUnet1D, ForwardIsDeterministicAndDependsOnStepAndCondition) {
  auto m = ConditionalUnet1D::Random(Small(), 2);
  ASSERT_TRUE(m.ok());
  Eigen::MatrixXf x = Eigen::MatrixXf::Random(2, 8);
  Eigen::VectorXf cond = Eigen::VectorXf::LinSpaced(6, -1, 1);
  Eigen::MatrixXf a, b, other_step, other_cond;
  ASSERT_TRUE(m->Forward(x, 5, cond, &a).ok());
  ASSERT_TRUE(m->Forward(x, 5, cond, &b).ok());
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.rows(), 2);
  EXPECT_EQ(a.cols(), 8);
  EXPECT_TRUE(a.allFinite());
  ASSERT_TRUE(m->Forward(x, 50, cond, &other_step).ok());
  ASSERT_TRUE(m->Forward(x, 5, -cond, &other_cond).ok());
  EXPECT_GT((a - other_step).cwiseAbs().maxCoeff(), 1e-4f);
  EXPECT_GT((a - other_cond).cwiseAbs().maxCoeff(), 1e-4f);
  // Wrong sizes are errors, not crashes.
  EXPECT_FALSE(m->Forward(Eigen::MatrixXf::Zero(2, 7), 5, cond, &a).ok());
  EXPECT_FALSE(m->Forward(x, 5, Eigen::VectorXf::Zero(5), &a).ok());
}

TEST(ConditionalUnet1D, ConfigIsValidatedAndRoundTrips) {
  ConditionalUnet1DConfig c = Small();
  auto back = ConditionalUnet1DConfig::FromJson(c.ToJson());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->ToJson(), c.ToJson());
  c.horizon = 25;  // two downsamplings need a multiple of 4
  EXPECT_FALSE(c.Validate().ok());
  c = Small();
  c.down_dims = {8, 10};  // 10 is not a multiple of 4 groups
  EXPECT_FALSE(c.Validate().ok());
  nlohmann::json j = Small().ToJson();
  j["down_dims"] = "64";
  EXPECT_FALSE(ConditionalUnet1DConfig::FromJson(j).ok());
  j.erase("down_dims");
  EXPECT_FALSE(ConditionalUnet1DConfig::FromJson(j).ok());
}

}  // namespace
}  // namespace prism
