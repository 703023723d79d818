// The wire contract: JobSpec, EpisodeRecord and ModelRef parse what they write, name the field that is
// wrong, and never throw on mutated input.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/contract/episode_record.h"
#include "common/contract/field_reader.h"
#include "common/contract/job_spec.h"
#include "common/contract/model_ref.h"
#include "common/tasks/task.h"
#include "common/util/random.h"

namespace prism::contract {
namespace {

using nlohmann::json;

JobSpec SampleJob() {
  JobSpec j;
  j.task = "pusht";
  j.method = Method::kPrismMppi;
  j.k = 64;
  j.s = 0.5;
  j.seed = 42;
  j.first_episode = 25;
  j.episodes = 25;
  j.planner.samples = 64;
  j.planner.prior_scale = 0.5f;
  j.planner.iterations = 3;
  j.protocol.budget = 40;
  j.models = ModelRef{"pusht-v2", std::string(64, 'a')};
  return j;
}

EpisodeRecord SampleRecord() {
  EpisodeRecord r;
  r.episode = 3;
  r.start_row = 812;
  r.goal_row = 837;
  r.success = true;
  r.steps_to_success = 31;
  r.steps = 31;
  r.final_distance = 4.25;
  r.plan_calls = 2;
  r.ms_per_plan = 11.5;
  r.prior_ms_per_plan = 0.04;
  return r;
}

TEST(JobSpec, RoundTripsAndStoresKAndSOnce) {
  const JobSpec j = SampleJob();
  const json wire = j.ToJson();
  EXPECT_EQ(wire["K"], 64);
  EXPECT_EQ(wire["s"], 0.5);
  EXPECT_FALSE(wire["planner"].contains("samples"));
  EXPECT_FALSE(wire["planner"].contains("prior_scale"));
  auto back = JobSpec::FromJson(wire);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->ToJson(), wire);
  EXPECT_EQ(back->planner.samples, 64);
  EXPECT_FLOAT_EQ(back->planner.prior_scale, 0.5f);
  EXPECT_EQ(back->planner.iterations, 3);
  EXPECT_EQ(back->protocol.budget, 40);
  EXPECT_EQ(back->ModelSetName(), "pusht-v2");
}

TEST(JobSpec, AxisRuleDropsKForBcAndSWithoutAPriorScale) {
  EXPECT_FALSE(AxesOf(Method::kBc, 128, 1.0).k.has_value());
  EXPECT_FALSE(AxesOf(Method::kBc, 128, 1.0).s.has_value());
  EXPECT_EQ(AxesOf(Method::kMppi, 128, 1.0).k, 128);
  EXPECT_FALSE(AxesOf(Method::kMppi, 128, 1.0).s.has_value());
  EXPECT_EQ(AxesOf(Method::kPrismMppi, 128, 2.0).s, 2.0);
  JobSpec j = SampleJob();
  j.method = Method::kMppi;
  json wire = j.ToJson();
  auto parsed = JobSpec::FromJson(wire);  // s given to a method without a prior scale
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("job.s must be null"), std::string::npos) << parsed.status().message();
  wire["s"] = nullptr;
  EXPECT_TRUE(JobSpec::FromJson(wire).ok());
  wire["K"] = nullptr;
  parsed = JobSpec::FromJson(wire);
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("job.K must be an integer"), std::string::npos) << parsed.status().message();
}

TEST(JobSpec, DpHasNoKAndNoSLikeBc) {
  EXPECT_FALSE(AxesOf(Method::kDp, 128, 1.0).k.has_value());
  EXPECT_FALSE(AxesOf(Method::kDp, 128, 1.0).s.has_value());
  JobSpec j = SampleJob();
  j.method = Method::kDp;
  j.k.reset();
  j.s.reset();
  json wire = j.ToJson();
  EXPECT_TRUE(wire["K"].is_null() && wire["s"].is_null()) << wire.dump();
  ASSERT_TRUE(JobSpec::FromJson(wire).ok());
  for (Method m : {Method::kBc, Method::kDp}) {  // a K is refused the same way for both
    json with_k = wire;
    with_k["method"] = std::string(MethodName(m));
    with_k["K"] = 32;
    auto parsed = JobSpec::FromJson(with_k);
    ASSERT_FALSE(parsed.ok());
    EXPECT_NE(parsed.status().message().find("job.K must be null for method " + std::string(MethodName(m))), std::string::npos)
        << parsed.status().message();
  }
}

TEST(JobSpec, LegacyPayloadsWithKInsideThePlannerParseWhenBothCopiesAgree) {
  json wire = SampleJob().ToJson();
  wire["planner"]["samples"] = 64;
  wire["planner"]["prior_scale"] = 0.5;
  EXPECT_TRUE(JobSpec::FromJson(wire).ok());
  wire["planner"]["samples"] = 128;
  auto parsed = JobSpec::FromJson(wire);
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("disagrees with job.K"), std::string::npos) << parsed.status().message();
}

TEST(JobSpec, ErrorsNameTheField) {
  const json good = SampleJob().ToJson();
  const std::vector<std::pair<std::function<void(json&)>, std::string>> cases = {
      {[](json& j) { j["seed"] = "7"; }, "job.seed must be an integer"},
      {[](json& j) { j["seed"] = -1; }, "job.seed must be an integer"},
      {[](json& j) { j["episodes"] = 0; }, "job.episodes must be an integer in [1"},
      {[](json& j) { j.erase("task"); }, "lacks the required field \"task\""},
      {[](json& j) { j["task"] = "pong"; }, "unknown task 'pong'"},
      {[](json& j) { j["method"] = "ppo"; }, "job.method"},
      {[](json& j) { j["K"] = 1e12; }, "job.K must be an integer"},
      {[](json& j) { j["s"] = -2; }, "job.s must be a finite number"},
      {[](json& j) { j["planner"] = 3; }, "job.planner must be an object"},
      {[](json& j) { j["planner"]["horizon"] = "5"; }, "job.planner"},
      {[](json& j) { j["protocol"]["budget"] = 0; }, "protocol.budget"},
      {[](json& j) { j["models"] = "../etc"; }, "job.models"},
      {[](json& j) { j["extra"] = 1; }, "unknown field \"extra\""},
  };
  for (const auto& [mutate, expected] : cases) {
    json bad = good;
    mutate(bad);
    auto parsed = JobSpec::FromJson(bad);
    ASSERT_FALSE(parsed.ok()) << bad.dump();
    EXPECT_NE(parsed.status().message().find(expected), std::string::npos)
        << "want '" << expected << "' in: " << parsed.status().message();
  }
}

TEST(JobSpec, TaskNamesMatchTheRegistry) { EXPECT_EQ(TaskNames(), prism::TaskNames()); }

TEST(EpisodeRecord, RoundTripsByteForByte) {
  const json wire = SampleRecord().ToJson();
  auto back = EpisodeRecord::FromJson(wire);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->ToJson().dump(), wire.dump());
  EpisodeRecord failed = SampleRecord();
  failed.success = false;
  failed.steps_to_success = -1;
  EXPECT_TRUE(failed.ToJson()["steps_to_success"].is_null());
  EXPECT_EQ(EpisodeRecord::FromJson(failed.ToJson())->ToJson(), failed.ToJson());
}

TEST(EpisodeRecord, ErrorsNameTheField) {
  json bad = SampleRecord().ToJson();
  bad["steps"] = -3;
  auto r = EpisodeRecord::FromJson(bad, "records[2]");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("records[2].steps must be an integer"), std::string::npos) << r.status().message();
  bad = SampleRecord().ToJson();
  bad["success"] = false;  // a first-success step on a failed episode
  r = EpisodeRecord::FromJson(bad);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("steps_to_success"), std::string::npos);
  bad = SampleRecord().ToJson();
  bad["steps_to_success"] = 99;  // after the last step
  EXPECT_FALSE(EpisodeRecord::FromJson(bad).ok());
  bad = SampleRecord().ToJson();
  bad.erase("steps_to_success");  // not tracked: accepted, stored as null
  EXPECT_TRUE(EpisodeRecord::FromJson(bad).ok());
}

TEST(ModelRef, AcceptsNamesAndPinsAndRefusesPaths) {
  EXPECT_TRUE(ModelRef::FromJson("pusht-v2.1_a").ok());
  auto pinned = ModelRef::FromJson({{"name", "v2"}, {"sha256", std::string(64, '0')}});
  ASSERT_TRUE(pinned.ok());
  EXPECT_EQ(pinned->ToJson(), json({{"name", "v2"}, {"sha256", std::string(64, '0')}}));
  for (const json& bad : {json("../../../../etc"), json("/etc"), json(""), json(".."), json("."), json("a/b"),
                          json(std::string(101, 'a')), json(3), json({{"name", "v2"}, {"sha256", "abc"}}),
                          json({{"name", "v2"}, {"sha256", std::string(64, 'A')}}), json({{"sha256", std::string(64, '0')}}),
                          json({{"name", "v2"}, {"path", "/etc"}}), json::array()})
    EXPECT_FALSE(ModelRef::FromJson(bad).ok()) << bad.dump();
  // The messages name the field.
  EXPECT_EQ(ModelRef::FromJson({{"name", "v2"}, {"path", "/etc"}}).status().message(),
            "models has an unknown field \"path\" (known: name, sha256)");
  EXPECT_EQ(ModelRef::FromJson({{"name", "v2"}, {"sha256", 3}}).status().message(),
            "models.sha256 must be a string of 1 to 64 characters, got integer 3");
  EXPECT_NE(ModelRef::FromJson(json({{"sha256", std::string(64, '0')}})).status().message().find("lacks the required field \"name\""),
            std::string::npos);
}

TEST(FieldReader, OptionalStringAndOnlyFields) {
  const json j = {{"a", "x"}, {"b", nullptr}, {"c", 5}};
  FieldReader r(j, "obj");
  EXPECT_EQ(r.OptionalString("a", 4), std::optional<std::string>("x"));
  EXPECT_EQ(r.OptionalString("b", 4), std::nullopt);
  EXPECT_EQ(r.OptionalString("missing", 4), std::nullopt);
  EXPECT_TRUE(r.status().ok());
  r.OnlyFields({"a", "b", "c"});
  EXPECT_TRUE(r.status().ok());
  r.OnlyFields({"a", "b"});
  EXPECT_EQ(r.status().message(), "obj has an unknown field \"c\" (known: a, b)");
  const json long_a = {{"a", "xyz"}};  // the reader keeps a reference: the object must outlive it
  FieldReader too_long(long_a, "obj");
  EXPECT_EQ(too_long.OptionalString("a", 2), std::nullopt);
  EXPECT_EQ(too_long.status().message(), "obj.a must be a string of 1 to 2 characters, got string \"xyz\"");
}

TEST(ModelRef, SetDigestIsSha256sumOfTheManifest) {
  const std::string dir = ::testing::TempDir() + "/prism_model_ref";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/wm.safetensors") << "abc";
  auto d = DigestModelSet(dir);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  // sha256("abc") is the standard test vector.
  EXPECT_EQ(d->files.at("wm.safetensors"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  ASSERT_EQ(d->files.size(), 1u);
  std::ofstream(dir + "/prior.safetensors") << "abc";
  auto both = DigestModelSet(dir);
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->files.size(), 2u);
  EXPECT_NE(both->sha256, d->sha256);
  auto parsed = ModelSetDigest::FromJson(both->ToJson());
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(parsed->ToJson(), both->ToJson());
  std::filesystem::remove_all(dir);
  EXPECT_EQ(DigestModelSet(dir).status().code(), StatusCode::kNotFound);
}

// Mutated payloads: every parser returns a Status (OK or an error), never throws or crashes.
json Mutate(const json& j, uint64_t key, int depth) {
  static const std::vector<json> kValues = {json(nullptr), json(true), json(-1), json(0), json(1e308), json(-1e308),
                                            json(18446744073709551615ull), json(INT64_MIN), json(""), json("x"),
                                            json::array(), json::object(), json(0.5), json(std::string(5000, 'z'))};
  if (!j.is_object() || j.empty()) return j;
  json out = j;
  auto it = out.begin();
  std::advance(it, static_cast<long>(CounterBits(key, 1) % out.size()));
  switch (CounterBits(key, 2) % 5) {
    case 0: out.erase(it.key()); break;
    case 1: *it = kValues[CounterBits(key, 3) % kValues.size()]; break;
    case 2: {  // deep nesting in place of a field
      json deep = 1;
      for (int i = 0; i < 200; ++i) deep = json::array({deep});
      *it = deep;
      break;
    }
    case 3: if (it->is_object() && depth < 3) *it = Mutate(*it, DeriveKey({key, 9}), depth + 1); break;
    default: out["unexpected_" + std::to_string(CounterBits(key, 4) % 3)] = kValues[CounterBits(key, 5) % kValues.size()];
  }
  return out;
}

TEST(Contract, MutatedPayloadsGiveErrorsNeverExceptions) {
  const json job = SampleJob().ToJson(), record = SampleRecord().ToJson();
  int job_errors = 0, record_errors = 0;
  for (uint64_t i = 0; i < 2000; ++i) {
    json j = job, r = record;
    const int rounds = 1 + static_cast<int>(CounterBits(i, 0) % 3);
    for (int m = 0; m < rounds; ++m) {
      j = Mutate(j, DeriveKey({i, static_cast<uint64_t>(m), 1}), 0);
      r = Mutate(r, DeriveKey({i, static_cast<uint64_t>(m), 2}), 0);
    }
    EXPECT_NO_THROW({
      auto pj = JobSpec::FromJson(j);
      job_errors += !pj.ok();
      if (pj.ok()) {
        EXPECT_TRUE(JobSpec::FromJson(pj->ToJson()).ok()) << j.dump();
      }
      auto pr = EpisodeRecord::FromJson(r);
      record_errors += !pr.ok();
    }) << j.dump() << "\n" << r.dump();
  }
  EXPECT_GT(job_errors, 700);  // the mutations do hit: most payloads are refused
  EXPECT_GT(record_errors, 700);
  for (const json& odd : {json(nullptr), json(3), json("job"), json::array({job}), json::object()}) {
    EXPECT_FALSE(JobSpec::FromJson(odd).ok());
    EXPECT_FALSE(EpisodeRecord::FromJson(odd).ok());
  }
}

TEST(EvalProtocol, ModesSetTheSixSwitchesAndFieldsOverrideThem) {
  EvalProtocol heldout;
  EXPECT_EQ(heldout.Mode(), "heldout");
  // The default protocol's JSON is unchanged by the switches, so stored payloads stay byte-identical.
  EXPECT_EQ(heldout.ToJson(), json({{"goal_offset", 25}, {"budget", 50}}));

  EvalProtocol ref;
  ASSERT_TRUE(ref.ApplyJson({{"mode", "reference"}}).ok());
  EXPECT_EQ(ref.Mode(), "reference");
  EXPECT_EQ(ref.pairs, PairSource::kTrainSet);
  EXPECT_TRUE(ref.stored_frames);
  EXPECT_TRUE(ref.set_state_substep);
  EXPECT_FALSE(ref.cem_std_floor);
  EXPECT_EQ(ref.history, 1);
  EXPECT_EQ(ref.warm_start, WarmStart::kShift);
  EXPECT_EQ(ref.ToJson()["mode"], "reference");

  // One switch alone is an ablation ("custom"); the preset applies before the other fields in any key order.
  EvalProtocol one;
  ASSERT_TRUE(one.ApplyJson({{"history", 1}}).ok());
  EXPECT_EQ(one.Mode(), "custom");
  EXPECT_EQ(one.ToJson()["history"], 1);
  EXPECT_EQ(one.ToJson()["pairs"], "eval");
  EvalProtocol mixed;
  ASSERT_TRUE(mixed.ApplyJson({{"stored_frames", false}, {"mode", "reference"}, {"budget", 60}}).ok());
  EXPECT_FALSE(mixed.stored_frames);
  EXPECT_TRUE(mixed.set_state_substep);
  EXPECT_EQ(mixed.budget, 60);
  EXPECT_EQ(mixed.Mode(), "custom");

  // Round trip through ToJson.
  for (const EvalProtocol& p : {heldout, ref, one, mixed}) {
    EvalProtocol back;
    ASSERT_TRUE(back.ApplyJson(p.ToJson()).ok()) << p.ToJson().dump();
    EXPECT_TRUE(back.SwitchesEqual(p));
    EXPECT_EQ(back.ToJson(), p.ToJson());
  }
  // Jobs carry it.
  JobSpec j = SampleJob();
  j.protocol = ref;
  auto parsed = JobSpec::FromJson(j.ToJson());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->protocol.Mode(), "reference");
}

TEST(EvalProtocol, ErrorsNameTheFieldAndChangeNothing) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"mode", "paper"}}, "mode"},           {{{"mode", 1}}, "mode"},
      {{{"pairs", "test"}}, "pairs"},          {{{"warm_start", true}}, "warm_start"},
      {{{"stored_frames", 1}}, "stored_frames"}, {{{"cem_std_floor", "no"}}, "cem_std_floor"},
      {{{"history", 17}}, "history"},          {{{"history", -1}}, "history"},
      {{{"history", 1.5}}, "history"},         {{{"budget", 0}}, "budget"},
      {{{"goal_offset", 10001}}, "goal_offset"}, {{{"set_state_substeps", true}}, "set_state_substeps"},
  };
  for (const auto& [j, field] : cases) {
    EvalProtocol p;
    std::vector<EvalProtocol::FieldError> bad;
    const Status st = p.ApplyJson(j, &bad);
    EXPECT_FALSE(st.ok()) << j.dump();
    ASSERT_EQ(bad.size(), 1u) << j.dump();
    EXPECT_EQ(bad[0].field, field) << j.dump() << ": " << st.message();
    EXPECT_EQ(bad[0].message, st.message());
    EXPECT_NE(st.message().find(field), std::string::npos) << st.message();
    EXPECT_EQ(p.Mode(), "heldout");
    EXPECT_EQ(p.budget, 50);
  }
  EvalProtocol p;
  EXPECT_FALSE(p.ApplyJson(json::array()).ok());
  // Every bad field is reported, in a fixed order, and the good ones change nothing either.
  std::vector<EvalProtocol::FieldError> bad;
  const Status st = p.ApplyJson({{"mode", "reference"}, {"pairs", "test"}, {"history", 99}, {"budget", 40}, {"substep", 1}}, &bad);
  EXPECT_FALSE(st.ok());
  std::vector<std::string> fields;
  for (const auto& e : bad) fields.push_back(e.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"substep", "pairs", "history"}));
  EXPECT_EQ(st.message(), bad[0].message);
  EXPECT_EQ(p.Mode(), "heldout");
  EXPECT_EQ(p.budget, 50);
}

}  // namespace
}  // namespace prism::contract
