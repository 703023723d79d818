// Sweep validation and grid expansion (server/sweep_spec.h).
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "server/sweep_spec.h"

namespace prism::server {
namespace {

using nlohmann::json;

StatusOr<SweepPlan> Plan(const json& spec, std::vector<FieldError>* errors, SweepLimits limits = {}) {
  return ValidateAndPlan(spec, limits, errors);
}

bool HasErrorAt(const std::vector<FieldError>& errors, const std::string& pointer) {
  for (const auto& e : errors)
    if (e.pointer == pointer) return true;
  return false;
}

TEST(SweepSpec, SchemaEnumsMatchTheCode) {
  std::ifstream in(PRISM_SOURCE_DIR "/schemas/sweep.schema.json");
  ASSERT_TRUE(in) << "schemas/sweep.schema.json missing";
  const json schema = json::parse(in);
  std::vector<std::string> tasks = schema["$defs"]["task"]["enum"], methods = schema["$defs"]["method"]["enum"];
  EXPECT_EQ(tasks, contract::TaskNames());
  EXPECT_EQ(methods, contract::MethodNames());
  std::vector<std::string> all;
  for (Method m : AllMethods()) all.emplace_back(MethodName(m));
  EXPECT_EQ(methods, all);
  // Every PlannerConfig field but K (samples) and s (prior_scale), which come from the grid.
  std::set<std::string> schema_planner, code_planner;
  for (const auto& k : schema["properties"]["planner"]["propertyNames"]["enum"]) schema_planner.insert(k.get<std::string>());
  const json defaults = PlannerConfig().ToJson();
  for (const auto& [k, _] : defaults.items())
    if (k != "samples" && k != "prior_scale") code_planner.insert(k);
  EXPECT_EQ(schema_planner, code_planner);
  // Every protocol field the contract writes (a non-default protocol writes them all).
  std::set<std::string> schema_protocol, code_protocol;
  for (const auto& [k, _] : schema["properties"]["protocol"]["properties"].items()) schema_protocol.insert(k);
  const json reference = contract::EvalProtocol::Reference().ToJson();
  for (const auto& [k, _] : reference.items()) code_protocol.insert(k);
  EXPECT_EQ(schema_protocol, code_protocol);
}

TEST(SweepSpec, ExpandsAndSkipsMeaninglessAxes) {
  std::vector<FieldError> errors;
  auto plan = Plan({{"name", "t"},
                    {"grid", {{"task", "pusht"}, {"method", {"bc", "mppi", "prism_mppi"}}, {"K", {32, 64}},
                              {"seed", {0, 1, 2}}, {"s", {0.5, 1.0}}}},
                    {"episodes", 10},
                    {"batch", 4}},
                   &errors);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  // cells: bc 1 + mppi 2 (K) + prism_mppi 4 (K x s) = 7; jobs per seed ceil(10/4) = 3.
  EXPECT_EQ(plan->cells, 7);
  EXPECT_EQ(plan->jobs.size(), 7u * 3 * 3);
  EXPECT_EQ(plan->episodes_total, 7 * 3 * 10);
  int bc = 0;
  for (const auto& j : plan->jobs) {
    if (j.method == Method::kBc) {
      ++bc;
      EXPECT_FALSE(j.k.has_value());
      EXPECT_FALSE(j.s.has_value());
    }
    if (j.method == Method::kMppi) {
      EXPECT_FALSE(j.s.has_value());
    }
    if (j.method == Method::kPrismMppi) {
      EXPECT_TRUE(j.s.has_value());
      EXPECT_EQ(j.planner.prior_scale, static_cast<float>(*j.s));  // what the worker runs
      EXPECT_EQ(j.ToJson()["s"].get<double>(), *j.s);               // stored once, at the top level
      EXPECT_FALSE(j.ToJson()["planner"].contains("prior_scale"));
    }
    if (j.k) {
      EXPECT_EQ(j.planner.samples, *j.k);
      EXPECT_EQ(j.ToJson()["K"].get<int>(), *j.k);
      EXPECT_FALSE(j.ToJson()["planner"].contains("samples"));
    }
  }
  EXPECT_EQ(bc, 9);
  // The batches of one seed tile its episodes.
  std::set<std::pair<int, int>> batches;
  for (const auto& j : plan->jobs)
    if (j.method == Method::kBc && j.seed == 0) batches.insert({j.first_episode, j.episodes});
  EXPECT_EQ(batches, (std::set<std::pair<int, int>>{{0, 4}, {4, 4}, {8, 2}}));
}

TEST(SweepSpec, DpDropsTheKAndSAxesLikeBc) {
  std::vector<FieldError> errors;
  auto plan = Plan({{"name", "t"},
                    {"grid", {{"task", {"pusht", "cube"}}, {"method", {"bc", "dp"}}, {"K", {32, 64, 128}}, {"s", {0.5, 1.0}}}},
                    {"episodes", 10}},
                   &errors);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  EXPECT_EQ(plan->cells, 4);  // (bc, dp) x 2 tasks: one cell each, whatever the K and s grids
  int dp = 0;
  for (const auto& j : plan->jobs)
    if (j.method == Method::kDp) {
      ++dp;
      EXPECT_FALSE(j.k.has_value());
      EXPECT_FALSE(j.s.has_value());
    }
  EXPECT_EQ(dp, 2);
}

TEST(SweepSpec, ScalarsAndDefaults) {
  std::vector<FieldError> errors;
  auto plan = Plan({{"name", "t"}, {"grid", {{"task", "cube"}, {"method", "oracle_mppi"}}}, {"planner", {{"iterations", 3}}}},
                   &errors);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  ASSERT_EQ(plan->jobs.size(), 2u);  // 50 episodes, default batch 25, seed 0
  EXPECT_EQ(plan->jobs[0].ToJson()["planner"]["iterations"], 3);
  EXPECT_EQ(plan->jobs[0].planner.samples, 128);
  EXPECT_EQ(plan->jobs[0].ToJson()["K"], 128);
  EXPECT_EQ(plan->jobs[0].seed, 0);
}

TEST(SweepSpec, CollectsEveryProblemWithPointers) {
  std::vector<FieldError> errors;
  auto plan = Plan({{"name", ""},
                    {"grid", {{"task", {"pusht", "mars"}}, {"method", "warp"}, {"K", {0, 5, 5}}, {"seed", -1}, {"s", json::array()}}},
                    {"episodes", "ten"},
                    {"planner", {{"bogus", 1}}},
                    {"protocol", {{"budget", 0}}},
                    {"extra", true}},
                   &errors);
  EXPECT_FALSE(plan.ok());
  for (const char* p : {"/name", "/grid/task/1", "/grid/method", "/grid/K/0", "/grid/K/2", "/grid/seed", "/grid/s",
                        "/episodes", "/planner", "/protocol/budget", "/extra"})
    EXPECT_TRUE(HasErrorAt(errors, p)) << p;
}

TEST(SweepSpec, ProtocolModesReachEveryJobAndBadSwitchesHavePointers) {
  std::vector<FieldError> errors;
  auto plan = Plan({{"name", "t"},
                    {"grid", {{"task", "pusht"}, {"method", "cem"}}},
                    {"protocol", {{"mode", "reference"}, {"history", 3}}}},
                   &errors);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  for (const auto& j : plan->jobs) {
    EXPECT_EQ(j.protocol.pairs, contract::PairSource::kTrainSet);
    EXPECT_EQ(j.protocol.history, 3);  // the field overrides the preset
    EXPECT_EQ(j.ToJson()["protocol"]["mode"], "custom");
  }
  // The default protocol's payload is what it was before the switches existed.
  auto plain = Plan({{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "cem"}}}}, &errors);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->jobs[0].ToJson()["protocol"], json({{"goal_offset", 25}, {"budget", 50}}));
  for (const auto& [protocol, pointer] : std::vector<std::pair<json, std::string>>{
           {{{"mode", "paper"}}, "/protocol/mode"},
           {{{"pairs", "test"}}, "/protocol/pairs"},
           {{{"history", 99}}, "/protocol/history"},
           {{{"substep", true}}, "/protocol/substep"},
           {json::array(), "/protocol"}}) {
    std::vector<FieldError> errs;
    EXPECT_FALSE(Plan({{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "cem"}}}, {"protocol", protocol}}, &errs).ok());
    EXPECT_TRUE(HasErrorAt(errs, pointer)) << protocol.dump();
  }
  // Every bad switch is reported, not only the first.
  std::vector<FieldError> errs;
  EXPECT_FALSE(Plan({{"name", "t"},
                     {"grid", {{"task", "pusht"}, {"method", "cem"}}},
                     {"protocol", {{"mode", "reference"}, {"pairs", "test"}, {"history", 99}, {"budget", 50}, {"substep", 1}}}},
                    &errs)
                   .ok());
  for (const char* pointer : {"/protocol/pairs", "/protocol/history", "/protocol/substep"}) EXPECT_TRUE(HasErrorAt(errs, pointer)) << pointer;
  EXPECT_FALSE(HasErrorAt(errs, "/protocol/mode"));
  EXPECT_FALSE(HasErrorAt(errs, "/protocol/budget"));
}

TEST(SweepSpec, RejectsWrongShapes) {
  for (const json& spec : {json::array(), json("x"), json{{"name", "t"}}, json{{"name", "t"}, {"grid", 3}},
                           json{{"name", "t"}, {"grid", {{"task", "pusht"}}}},
                           json{{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "mppi"}, {"K", 2.5}}}},
                           json{{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "mppi"}, {"K", true}}}},
                           json{{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "mppi"}, {"K", -3}}}},
                           json{{"name", "t"}, {"grid", {{"task", "pusht"}, {"method", "mppi"}}}, {"planner", {{"samples", 8}}}},
                           json{{"name", "t"}, {"grid", {{"task", json::array()}, {"method", "mppi"}}}}}) {
    std::vector<FieldError> errors;
    EXPECT_FALSE(Plan(spec, &errors).ok()) << spec.dump();
    EXPECT_FALSE(errors.empty()) << spec.dump();
  }
}

TEST(SweepSpec, GridCap) {
  std::vector<FieldError> errors;
  json seeds = json::array();
  for (int i = 0; i < 100; ++i) seeds.push_back(i);
  SweepLimits limits;
  limits.max_jobs = 199;
  auto plan = Plan({{"name", "big"}, {"grid", {{"task", "pusht"}, {"method", "mppi"}, {"seed", seeds}}}, {"episodes", 50}},
                   &errors, limits);
  EXPECT_FALSE(plan.ok());
  ASSERT_TRUE(HasErrorAt(errors, "/grid"));
  EXPECT_NE(errors[0].message.find("200 jobs"), std::string::npos) << errors[0].message;
}

TEST(SweepSpec, CanonicalSpecIgnoresKeyOrder) {
  std::vector<FieldError> errors;
  auto a = Plan(json::parse(R"({"name":"x","grid":{"task":"pusht","method":"mppi"}})"), &errors);
  auto b = Plan(json::parse(R"({ "grid": {"method":"mppi", "task":"pusht"}, "name":"x" })"), &errors);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->canonical_spec, b->canonical_spec);
}

}  // namespace
}  // namespace prism::server
