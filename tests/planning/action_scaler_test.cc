#include "common/planning/action_scaler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace prism {
namespace {

TEST(ActionScaler, FitsPopulationStatisticsSkippingNanRows) {
  Eigen::MatrixXf rows(5, 2);
  rows << 1, 10,  //
      2, 10,      //
      NAN, 3,     // ignored
      3, 10,      //
      6, 10;      // column 2 is constant
  auto s = ActionScaler::Fit(rows);
  ASSERT_TRUE(s.ok());
  EXPECT_FLOAT_EQ(s->mean()[0], 3.0f);
  EXPECT_FLOAT_EQ(s->mean()[1], 10.0f);
  // population variance of {1, 2, 3, 6}: (4 + 1 + 0 + 9) / 4 = 3.5
  EXPECT_NEAR(s->scale()[0], std::sqrt(3.5), 1e-6);
  EXPECT_FLOAT_EQ(s->scale()[1], 1.0f);  // zero std -> 1, as scikit-learn
}

TEST(ActionScaler, TransformAndInverseRoundTrip) {
  ActionScaler s(Eigen::Vector2f(1.0f, -2.0f), Eigen::Vector2f(0.5f, 4.0f));
  std::vector<float> a = {2.0f, 2.0f, 0.0f, -6.0f, 1.0f, -2.0f};  // three 2-D actions
  const std::vector<float> original = a;
  s.Transform(a.data(), 3);
  EXPECT_FLOAT_EQ(a[0], 2.0f);   // (2 - 1) / 0.5
  EXPECT_FLOAT_EQ(a[1], 1.0f);   // (2 + 2) / 4
  EXPECT_FLOAT_EQ(a[3], -1.0f);  // (-6 + 2) / 4
  s.Inverse(a.data(), 3);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], original[i], 1e-6);
}

TEST(ActionScaler, JsonRoundTripAndErrors) {
  ActionScaler s(Eigen::Vector2f(1.0f, -2.0f), Eigen::Vector2f(0.5f, 4.0f));
  auto back = ActionScaler::FromJson(s.ToJson());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->mean(), s.mean());
  EXPECT_EQ(back->scale(), s.scale());
  EXPECT_FALSE(ActionScaler::FromJson(nlohmann::json::parse(R"({"mean": [0]})")).ok());
  EXPECT_FALSE(ActionScaler::FromJson(nlohmann::json::parse(R"({"mean": [0], "scale": [0]})")).ok());
  EXPECT_FALSE(ActionScaler::FromJson(nlohmann::json::parse(R"({"mean": [0, 1], "scale": [1]})")).ok());
  EXPECT_FALSE(ActionScaler::FromJson(nlohmann::json::parse(R"({"mean": ["a"], "scale": [1]})")).ok());
  Eigen::MatrixXf all_nan = Eigen::MatrixXf::Constant(2, 2, NAN);
  EXPECT_FALSE(ActionScaler::Fit(all_nan).ok());
}

}  // namespace
}  // namespace prism
