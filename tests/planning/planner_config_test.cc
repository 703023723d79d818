#include "common/planning/planner_config.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace prism {
namespace {

TEST(PlannerConfig, PaperDefaults) {
  PlannerConfig c;
  EXPECT_EQ(c.iterations, 30);
  EXPECT_EQ(c.horizon, 5);
  EXPECT_EQ(c.action_block, 5);
  EXPECT_EQ(c.samples, 128);
  EXPECT_FLOAT_EQ(c.temperature, 0.5f);
  EXPECT_EQ(c.topk, 30);
  EXPECT_FLOAT_EQ(c.sigma_pi, 1.0f);
  EXPECT_FLOAT_EQ(c.sigma_floor, 0.05f);
  EXPECT_FLOAT_EQ(c.prior_scale, 1.0f);
  EXPECT_EQ(c.ExecutedBlocks(), 5);  // receding_horizon 0 = all H blocks
  EXPECT_EQ(c.PlanSize(2), 50);
  EXPECT_TRUE(c.Validate().ok());
}

TEST(PlannerConfig, JsonOverridesApplyAndRoundTrip) {
  PlannerConfig c;
  EXPECT_FALSE(c.clip_actions);
  ASSERT_TRUE(c.ApplyJson(nlohmann::json::parse(
                              R"({"samples": 32, "prior_scale": 1e4, "receding_horizon": 1, "clip_actions": true})"))
                  .ok());
  EXPECT_TRUE(c.clip_actions);
  EXPECT_EQ(c.samples, 32);
  EXPECT_FLOAT_EQ(c.prior_scale, 1e4f);
  EXPECT_EQ(c.ExecutedBlocks(), 1);
  PlannerConfig d;
  ASSERT_TRUE(d.ApplyJson(c.ToJson()).ok());
  EXPECT_EQ(d.ToJson(), c.ToJson());
}

TEST(PlannerConfig, PrecisionParsesAndAppearsInJsonOnlyWhenNotFp32) {
  PlannerConfig c;
  EXPECT_EQ(c.precision, Precision::kFp32);
  EXPECT_FALSE(c.ToJson().contains("precision")) << "fp32 configurations keep their JSON";
  ASSERT_TRUE(c.ApplyJson(nlohmann::json::parse(R"({"precision": "bf16"})")).ok());
  EXPECT_EQ(c.precision, Precision::kBf16);
  EXPECT_EQ(c.ToJson().at("precision"), "bf16");
  PlannerConfig d;
  ASSERT_TRUE(d.ApplyJson(c.ToJson()).ok());
  EXPECT_EQ(d.precision, Precision::kBf16);
  ASSERT_TRUE(d.ApplyJson(nlohmann::json::parse(R"({"precision": "fp32"})")).ok());
  EXPECT_EQ(d.precision, Precision::kFp32);
  for (const char* bad : {R"({"precision": "fp16"})", R"({"precision": 16})"}) {
    Status s = d.ApplyJson(nlohmann::json::parse(bad));
    EXPECT_FALSE(s.ok()) << bad;
    EXPECT_NE(s.message().find("planner.precision"), std::string::npos) << s.message();
  }
}

TEST(PlannerConfig, BadOverridesAreRejectedAndLeaveConfigUnchanged) {
  PlannerConfig c;
  const nlohmann::json before = c.ToJson();
  Status s = c.ApplyJson(nlohmann::json::parse(R"({"sampels": 32})"));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("sampels"), std::string::npos);
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"({"samples": "many"})")).ok());
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"({"samples": 1.5})")).ok());
  s = c.ApplyJson(nlohmann::json::parse(R"({"samples": 0})"));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("planner.samples"), std::string::npos);
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"({"temperature": 0})")).ok());
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"({"receding_horizon": 6})")).ok());
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"([1, 2])")).ok());
  s = c.ApplyJson(nlohmann::json::parse(R"({"clip_actions": 1})"));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("true or false"), std::string::npos) << s.message();
  // A valid field next to an invalid one must not be applied either.
  EXPECT_FALSE(c.ApplyJson(nlohmann::json::parse(R"({"iterations": 3, "topk": -1})")).ok());
  EXPECT_EQ(c.ToJson(), before);
}

}  // namespace
}  // namespace prism
