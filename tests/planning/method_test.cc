#include "common/planning/method.h"

#include <gtest/gtest.h>

namespace prism {
namespace {

TEST(Method, NamesRoundTrip) {
  const std::vector<std::string> expected = {"bc", "mppi", "mppi_warm", "prism_mppi", "prism_cem", "cem", "oracle_mppi", "oracle_cem", "dp"};
  ASSERT_EQ(AllMethods().size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(MethodName(AllMethods()[i]), expected[i]);
    auto m = ParseMethod(expected[i]);
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(*m, AllMethods()[i]);
  }
}

TEST(Method, UnknownNameListsValidOnes) {
  auto m = ParseMethod("prism");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.status().message().find("prism_mppi"), std::string::npos);
  EXPECT_NE(m.status().message().find("'prism'"), std::string::npos);
}

TEST(Method, Properties) {
  EXPECT_EQ(MethodInitMode(Method::kMppi), InitMode::kNone);
  EXPECT_EQ(MethodInitMode(Method::kCem), InitMode::kNone);
  EXPECT_EQ(MethodInitMode(Method::kMppiWarm), InitMode::kWarmStart);
  EXPECT_EQ(MethodInitMode(Method::kPrismMppi), InitMode::kPog);
  EXPECT_EQ(MethodInitMode(Method::kPrismCem), InitMode::kPog);
  EXPECT_EQ(MethodOptimizer(Method::kPrismCem), Optimizer::kCem);
  EXPECT_EQ(MethodOptimizer(Method::kPrismMppi), Optimizer::kMppi);
  EXPECT_EQ(MethodOptimizer(Method::kBc), Optimizer::kNone);
  EXPECT_TRUE(MethodUsesPrior(Method::kBc));
  EXPECT_FALSE(MethodUsesPrior(Method::kMppi));
  EXPECT_FALSE(MethodUsesPrior(Method::kCem));
  EXPECT_FALSE(MethodUsesSamples(Method::kBc));
  EXPECT_FALSE(MethodUsesWorldModel(Method::kOracleMppi));
  EXPECT_FALSE(MethodUsesWorldModel(Method::kOracleCem));
  EXPECT_TRUE(MethodIsOracle(Method::kOracleCem));
  EXPECT_FALSE(MethodIsOracle(Method::kCem));
  EXPECT_EQ(MethodOptimizer(Method::kOracleCem), Optimizer::kCem);
  EXPECT_EQ(MethodInitMode(Method::kOracleCem), InitMode::kNone);
  // dp: a planner-free policy over the world model's embeddings (no K, no s, no prior, no predictor).
  EXPECT_TRUE(MethodUsesDiffusionPolicy(Method::kDp));
  EXPECT_FALSE(MethodUsesDiffusionPolicy(Method::kBc));
  EXPECT_FALSE(MethodUsesSamples(Method::kDp));
  EXPECT_FALSE(MethodUsesPrior(Method::kDp));
  EXPECT_FALSE(MethodUsesPriorScale(Method::kDp));
  EXPECT_FALSE(MethodUsesWorldModel(Method::kDp));
  EXPECT_FALSE(MethodIsOracle(Method::kDp));
  EXPECT_EQ(MethodOptimizer(Method::kDp), Optimizer::kNone);
}

}  // namespace
}  // namespace prism
