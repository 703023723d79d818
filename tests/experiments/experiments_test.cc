// The experiment suite's pieces without a server: experiment files (the shipped ones must be valid
// sweeps), pooled outcomes and paired comparisons, the nightly verdicts, the report's claims.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "common/contract/episode_record.h"
#include "common/contract/job_spec.h"
#include "common/results/outcomes.h"
#include "experiments/experiment_file.h"
#include "experiments/nightly.h"
#include "experiments/provenance.h"
#include "experiments/reproduction_report.h"
#include "experiments/svg_plot.h"
#include "server/job_store.h"
#include "server/results.h"
#include "server/sweep_spec.h"

namespace prism::experiments {
namespace {

using nlohmann::json;

json Row(const std::string& task, const std::string& method, int K, double s, int seed, int episode, bool ok,
         double prior_ms = 0.1) {
  contract::EpisodeRecord rec;  // the worker's record, as the server stores it
  rec.episode = episode;
  rec.success = ok;
  rec.steps = ok ? 20 : 50;
  rec.steps_to_success = ok ? 20 : -1;
  rec.plan_calls = 2;
  rec.ms_per_plan = 10.0;
  rec.prior_ms_per_plan = prior_ms;
  json r = {{"task", task}, {"method", method}, {"seed", seed}, {"episode", episode}, {"success", ok},
            {"plan_calls", 2}, {"ms_per_plan", 10.0}, {"record", rec.ToJson()}};
  r["K"] = (method == "bc" || method == "dp") ? json(nullptr) : json(K);
  r["s"] = (method == "mppi" || method == "cem" || method == "bc" || method == "dp" || method == "oracle_mppi" || method == "oracle_cem")
               ? json(nullptr)
               : json(s);
  return r;
}

// Fills a cell with `rate` successes per seed: episodes [0, n) succeed where e < rate * n.
void Fill(OutcomeTable& t, const std::string& task, const std::string& method, int K, double rate, int n = 50,
          std::vector<int> seeds = {0, 1, 42}, double s = 1.0, const std::string& variant = "{}") {
  for (int seed : seeds)
    for (int e = 0; e < n; ++e) ASSERT_TRUE(t.AddEpisode(Row(task, method, K, s, seed, e, e < rate * n), variant).ok());
}

TEST(ExperimentFiles, ShippedSweepsAreValidForTheServer) {
  auto all = LoadExperiments(std::string(PRISM_SOURCE_DIR) + "/bench/sweeps");
  ASSERT_TRUE(all.ok()) << all.status().message();
  std::vector<std::string> names;
  for (const auto& e : *all) {
    names.push_back(e.name);
    for (const auto& s : e.sweeps) {
      std::vector<server::FieldError> errors;
      auto plan = server::ValidateAndPlan(s, server::SweepLimits{}, &errors);
      EXPECT_TRUE(plan.ok()) << e.path << ": " << plan.status().message();
    }
  }
  EXPECT_EQ(names, (std::vector<std::string>{"main", "variance", "planner", "prior_scale", "sigma_floor"}));
  auto nightly = LoadExperiment(std::string(PRISM_SOURCE_DIR) + "/bench/nightly.json");
  ASSERT_TRUE(nightly.ok()) << nightly.status().message();
  for (const auto& s : nightly->sweeps) {
    std::vector<server::FieldError> errors;
    EXPECT_TRUE(server::ValidateAndPlan(s, server::SweepLimits{}, &errors).ok());
  }
}

TEST(ExperimentFiles, OnlyNamesAnUnknownExperiment) {
  auto r = LoadExperiments(std::string(PRISM_SOURCE_DIR) + "/bench/sweeps", "main,nope");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("no experiment named 'nope'"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("sigma_floor"), std::string::npos);
  auto kept = LoadExperiments(std::string(PRISM_SOURCE_DIR) + "/bench/sweeps", "planner,main");
  ASSERT_TRUE(kept.ok());
  ASSERT_EQ(kept->size(), 2u);
  EXPECT_EQ((*kept)[0].name, "main");
}

TEST(ExperimentFiles, PlannerVariantIsCanonical) {
  EXPECT_EQ(PlannerVariant(json{{"name", "x"}}), "{}");
  EXPECT_EQ(PlannerVariant(json{{"planner", {{"topk", 3}, {"sigma_floor", 0.1}}}}),
            PlannerVariant(json::parse(R"({"planner": {"sigma_floor": 0.1, "topk": 3}})")));
}

TEST(Outcomes, ComparePairsBySeedAndEpisode) {
  OutcomeTable t;
  // a solves episodes 0-29 of 50, b solves 0-19: 10 discordant pairs per seed, all for a.
  Fill(t, "pusht", "prism_mppi", 32, 0.6);
  Fill(t, "pusht", "mppi", 32, 0.4);
  const CellOutcomes* a = t.Find(CellKey::Make("pusht", "prism_mppi", 32));
  const CellOutcomes* b = t.Find(CellKey::Make("pusht", "mppi", 32));
  ASSERT_TRUE(a && b);
  const Comparison c = Compare(*a, *b);
  EXPECT_EQ(c.seeds, 3);
  EXPECT_EQ(c.episodes, 150);
  EXPECT_NEAR(c.diff, 0.2, 1e-12);
  EXPECT_EQ(c.mcnemar.b, 30);
  EXPECT_EQ(c.mcnemar.c, 0);
  EXPECT_LT(c.mcnemar.p_value, 1e-6);
  ASSERT_TRUE(c.t.has_value());
  EXPECT_DOUBLE_EQ(c.t->p_value, 0.0);  // a constant non-zero shift
  EXPECT_NEAR(a->Rate().mean, 0.6, 1e-12);
}

TEST(Outcomes, RepeatsAreCheckedAndJsonRoundTrips) {
  OutcomeTable t;
  Fill(t, "cube", "bc", 0, 0.5, 10, {0});
  Fill(t, "cube", "bc", 0, 0.5, 10, {0});  // the same outcomes again: repeats, no conflicts
  EXPECT_EQ(t.repeats(), 10);
  EXPECT_EQ(t.conflicts(), 0);
  ASSERT_TRUE(t.AddEpisode(Row("cube", "bc", 0, 1, 0, 0, false), "{}").ok());  // episode 0 succeeded before
  EXPECT_EQ(t.conflicts(), 1);
  Fill(t, "cube", "prism_cem", 32, 0.3, 10, {0, 1}, 1.0, R"({"sigma_floor":0.1})");
  auto back = OutcomeTable::FromJson(t.ToJson());
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->cells().size(), t.cells().size());
  for (const auto& [k, c] : t.cells()) {
    const CellOutcomes* d = back->Find(k);
    ASSERT_NE(d, nullptr) << k.ToString();
    EXPECT_EQ(d->success, c.success);
    EXPECT_EQ(d->ms_per_plan, c.ms_per_plan);
  }
  EXPECT_EQ(back->repeats(), t.repeats());  // the determinism check survives a rebuild from the file
  EXPECT_EQ(back->conflicts(), 1);
  EXPECT_FALSE(OutcomeTable::FromJson(json{{"cells", json::array()}}).ok());
}

TEST(Provenance, ModelDigestCoversTheDiffusionPolicyFile) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / "prism_model_digest";
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  EXPECT_EQ(ModelDigest(d.string()), "absent");
  std::ofstream(d / "wm.safetensors") << "wm";
  const std::string wm_only = ModelDigest(d.string());
  std::ofstream(d / "dp.safetensors") << "dp";
  const std::string with_dp = ModelDigest(d.string());
  std::ofstream(d / "dp.safetensors") << "dp2";
  EXPECT_NE(wm_only, with_dp);  // stored dp cells are reused only for the same dp file
  EXPECT_NE(with_dp, ModelDigest(d.string()));
  std::filesystem::remove_all(d);
}

OutcomeTable NightlyRun(double prism_rate) {
  OutcomeTable t;
  Fill(t, "pusht", "mppi", 32, 0.4, 50, {0, 1}, 1.0, "nightly/main");
  Fill(t, "pusht", "prism_mppi", 32, prism_rate, 50, {0, 1}, 1.0, "nightly/main");
  return t;
}

TEST(Nightly, UnchangedRunIsNoRegression) {
  const json latency = {{"pusht", {{"ms_per_plan_median", 40.0}, {"method", "prism_mppi"}, {"K", 128}}}};
  const json base = MakeBaseline(NightlyRun(0.6), latency, {{"commit", "abc"}});
  auto r = CompareWithBaseline(base, NightlyRun(0.6), latency, NightlyThresholds{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->regression) << r->table;
  EXPECT_EQ(r->report["cells"].size(), 2u);
}

TEST(Nightly, SignificantDropIsARegressionThatNamesTheCell) {
  const json base = MakeBaseline(NightlyRun(0.6), json::object(), {});
  auto r = CompareWithBaseline(base, NightlyRun(0.3), json::object(), NightlyThresholds{});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->regression);
  ASSERT_EQ(r->report["regressions"].size(), 1u);
  const std::string line = r->report["regressions"][0].get<std::string>();
  EXPECT_NE(line.find("pusht prism_mppi K=32"), std::string::npos) << line;
  EXPECT_NE(line.find("60.0% -> 30.0%"), std::string::npos) << line;
}

TEST(Nightly, SmallDropAndImprovementAreNotRegressions) {
  const json base = MakeBaseline(NightlyRun(0.6), json::object(), {});
  // 2 of 100 matched episodes lost: p = 0.5.
  auto small = CompareWithBaseline(base, NightlyRun(0.58), json::object(), NightlyThresholds{});
  ASSERT_TRUE(small.ok());
  EXPECT_FALSE(small->regression) << small->table;
  auto better = CompareWithBaseline(base, NightlyRun(0.9), json::object(), NightlyThresholds{});
  ASSERT_TRUE(better.ok());
  EXPECT_FALSE(better->regression);
  EXPECT_EQ(better->report["cells"][1]["verdict"], "improved");
}

TEST(Nightly, LatencyIsJudgedByRatioWithAMargin) {
  const json base = MakeBaseline(NightlyRun(0.6), {{"pusht", {{"ms_per_plan_median", 40.0}}}}, {});
  NightlyThresholds th;
  th.latency_margin = 0.5;
  auto noisy = CompareWithBaseline(base, NightlyRun(0.6), {{"pusht", {{"ms_per_plan_median", 55.0}}}}, th);
  ASSERT_TRUE(noisy.ok());
  EXPECT_FALSE(noisy->regression);
  auto slow = CompareWithBaseline(base, NightlyRun(0.6), {{"pusht", {{"ms_per_plan_median", 70.0}}}}, th);
  ASSERT_TRUE(slow.ok());
  EXPECT_TRUE(slow->regression);
  EXPECT_NE(slow->report["regressions"][0].get<std::string>().find("latency"), std::string::npos);
}

TEST(Nightly, ChangedSweepIsAnErrorNotAPass) {
  const json base = MakeBaseline(NightlyRun(0.6), json::object(), {});
  OutcomeTable other;
  Fill(other, "pusht", "mppi", 32, 0.4, 50, {0, 1}, 1.0, "nightly/main");
  auto r = CompareWithBaseline(base, other, json::object(), NightlyThresholds{});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("--update-baseline"), std::string::npos);
  EXPECT_FALSE(CompareWithBaseline(json{{"format", "x"}}, other, json::object(), NightlyThresholds{}).ok());
}

TEST(Report, ClaimVerdictsFollowTheMeasuredDifferences) {
  OutcomeTable t;
  for (const std::string task : {"pusht", "cube"}) {
    for (int K : {32, 64, 128}) {
      Fill(t, task, "mppi", K, 0.4);
      Fill(t, task, "prism_mppi", K, 0.8);
      Fill(t, task, "mppi_warm", K, 0.8);  // as good as PRISM: "beats warm-start" must not hold
    }
    Fill(t, task, "bc", 0, 0.3);
  }
  ReportInputs in;
  in.outcomes = &t;
  in.paper = json::object();
  const Report r = BuildReproductionReport(in);
  ASSERT_EQ(r.claims.size(), 7u);
  EXPECT_EQ(r.claims[0]["verdict"], "holds");           // beats vanilla everywhere
  EXPECT_EQ(r.claims[1]["verdict"], "does not hold");   // equal to warm-start
  EXPECT_EQ(r.claims[2]["verdict"], "holds");           // K=32 PRISM >= K=128 vanilla
  EXPECT_EQ(r.claims[3]["verdict"], "not run");         // no PRISM-CEM cells
  EXPECT_EQ(r.claims[5]["verdict"], "holds");           // BC below PRISM
  EXPECT_EQ(r.claims[6]["verdict"], "holds");           // 0.1 ms prior time
  EXPECT_NE(r.markdown.find("## 6. The paper's claims, checked"), std::string::npos);
  EXPECT_EQ(r.files.count("reproduction/success-vs-K-pusht.svg"), 1u);
}

TEST(Report, DiffusionPolicyGetsItsMainTableRowAndTheTwoClaimsWhenItRan) {
  OutcomeTable t;
  for (const std::string task : {"pusht", "cube"}) {
    Fill(t, task, "mppi", 128, 0.4);
    Fill(t, task, "prism_mppi", 128, 0.8);
  }
  ReportInputs in;
  in.outcomes = &t;
  in.paper = {{"success", {{"pusht", {{"dp", {{"-", {41, 10}}}}}}}}};
  const Report without = BuildReproductionReport(in);
  EXPECT_EQ(without.markdown.find("| Diffusion Policy (dp) |"), std::string::npos);
  EXPECT_NE(without.markdown.find("Diffusion Policy (method `dp`) was not in this run"), std::string::npos);
  Fill(t, "pusht", "dp", 0, 0.3);
  Fill(t, "cube", "dp", 0, 0.8);  // the same episodes as PRISM-MPPI: comparable
  const Report with = BuildReproductionReport(in);
  EXPECT_NE(with.markdown.find("| Diffusion Policy (dp) | 30 ± 0 (41 ± 10) | ″ | ″ | 80 ± 0 | ″ | ″ |"), std::string::npos)
      << with.markdown;
  ASSERT_EQ(with.claims.size(), without.claims.size() + 2);
  const json& below = with.claims[6];
  const json& comparable = with.claims[7];
  EXPECT_EQ(below["claim"], "Diffusion Policy is below PRISM-MPPI on PushT");
  EXPECT_EQ(below["verdict"], "holds") << below.dump();
  EXPECT_NE(comparable["claim"].get<std::string>().find("comparable"), std::string::npos);
  EXPECT_EQ(comparable["verdict"], "holds") << comparable.dump();
}

TEST(Report, TheMainTableUnderBothProtocolsSitsBesideTheOwnOne) {
  OutcomeTable heldout, reference;
  Fill(heldout, "cube", "prism_mppi", 32, 0.62);
  Fill(reference, "cube", "prism_mppi", 32, 0.86);
  Fill(reference, "pusht", "mppi", 64, 0.30);  // a cell only the other protocol ran
  ReportInputs in;
  in.outcomes = &heldout;
  in.paper = {{"success", {{"cube", {{"prism_mppi", {{"32", {79, 2}}}}}}}}};
  const Report plain = BuildReproductionReport(in);
  EXPECT_EQ(plain.markdown.find("under both protocols"), std::string::npos);
  EXPECT_NE(plain.markdown.find("| evaluation protocol (docs/protocols.md) | heldout |"), std::string::npos);
  in.other_protocol = &reference;
  in.other_protocol_name = "reference";
  const Report both = BuildReproductionReport(in);
  EXPECT_NE(both.markdown.find("### The main table under both protocols"), std::string::npos);
  EXPECT_NE(both.markdown.find("| task | method | K | heldout | reference | paper |"), std::string::npos);
  EXPECT_NE(both.markdown.find("| Cube | PRISM-MPPI | 32 | 62 ± 0 | 86 ± 0 | 79 ± 2 |"), std::string::npos) << both.markdown;
  EXPECT_NE(both.markdown.find("| PushT | Vanilla MPPI | 64 | - | 30 ± 0 |"), std::string::npos) << both.markdown;
  // The claims are this document's protocol's.
  EXPECT_EQ(both.claims.dump(), plain.claims.dump());
}

TEST(Report, AsymptoteClaimUsesTheWithinRule) {
  OutcomeTable t;
  for (const std::string task : {"pusht", "cube"}) {
    Fill(t, task, "mppi", 128, 0.40);
    Fill(t, task, "prism_mppi", 128, task == "pusht" ? 0.42 : 0.80, 50, {0, 1, 42}, 1e4);
  }
  ReportInputs in;
  in.outcomes = &t;
  const Report r = BuildReproductionReport(in);
  EXPECT_EQ(r.claims[4]["verdict"], "does not hold") << r.claims[4].dump();  // cube is 40 points off, significantly
  ASSERT_EQ(r.claims[4]["comparisons"].size(), 2u);
  EXPECT_EQ(r.claims[4]["comparisons"][0]["verdict"], "holds");  // pusht: 2 points
}

TEST(SvgPlot, DrawsEverySeriesAndReference) {
  PlotSpec p;
  p.title = "t <&>";
  p.log_x = true;
  p.series = {{"a", {0.1, 1, 1e4}, {0.2, 0.5, 0.4}, {0.1, 0, 0.05}}, {"b", {1}, {0.3}, {}}};
  p.references = {{"ref", 0.4}};
  const std::string svg = RenderSvg(p);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("t &lt;&amp;&gt;"), std::string::npos);
  size_t n = 0;
  for (size_t pos = 0; (pos = svg.find("<polyline", pos)) != std::string::npos; ++pos) ++n;
  EXPECT_EQ(n, 2u);
  EXPECT_NE(svg.find("1e4"), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

// The server's /results and the report's numbers come from one results model: on a sweep cancelled partway, with
// cells holding different episodes, the per-seed rates, means, paired t-test and McNemar agree exactly.
TEST(ResultsModel, ServerResultsAndReportAgreeOnACancelledPartialSweep) {
  const std::string dir = ::testing::TempDir() + "/prism_results_agree";
  std::filesystem::remove_all(dir);
  auto store = server::JobStore::Open(dir + "/prism.db", server::StoreOptions{});
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  const json spec = {{"name", "agree"},
                     {"grid", {{"task", "pusht"}, {"method", {"mppi", "prism_mppi"}}, {"K", 8}, {"seed", {0, 1, 2}}}},
                     {"episodes", 8},
                     {"batch", 1}};
  std::vector<server::FieldError> errors;
  auto plan = server::ValidateAndPlan(spec, server::SweepLimits{}, &errors);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  auto created = (*store)->CreateSweep(*plan, std::nullopt);
  ASSERT_TRUE(created.ok());
  // Finish a deterministic, uneven subset of the jobs (so the two cells hold different episodes), then cancel.
  int finished = 0, left = 0;
  for (;;) {
    auto claim = (*store)->Claim("w");
    ASSERT_TRUE(claim.ok());
    if (!*claim) break;
    auto job = contract::JobSpec::FromJson((*claim)->payload);
    ASSERT_TRUE(job.ok()) << job.status().ToString();
    const int e = job->first_episode, m = job->method == Method::kMppi ? 1 : 2;
    if ((e * 7 + static_cast<int>(job->seed) * 3 + m) % 4 == 0) {
      ++left;  // left running: the cancel finds it unfinished
      continue;
    }
    contract::EpisodeRecord r;
    r.episode = e;
    r.success = (e * m + static_cast<int>(job->seed)) % 3 != 0;
    r.steps = r.success ? 10 + e : 50;
    r.steps_to_success = r.success ? r.steps : -1;
    r.plan_calls = 2;
    r.ms_per_plan = 5.0 + e;
    ASSERT_TRUE((*store)->Complete((*claim)->id, (*claim)->lease_token, json::array({r.ToJson()}), json::object()).ok());
    ++finished;
  }
  ASSERT_GT(left, 4);
  ASSERT_GT(finished, 20);
  ASSERT_TRUE((*store)->CancelSweep(created->id).ok());
  auto rows = (*store)->SweepEpisodes(created->id);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(static_cast<int>(rows->size()), finished);

  const json results = server::AggregateResults(*rows, "mppi");
  OutcomeTable report;  // what prism reproduce builds from GET /episodes
  for (const auto& row : *rows) ASSERT_TRUE(report.AddEpisode(row.ToJson(), "{}").ok());
  ASSERT_EQ(results["cells"].size(), report.cells().size());
  bool partial_pairs = false;
  for (const json& c : results["cells"]) {
    const CellKey key = CellKey::Make(c["task"], c["method"], c["K"].get<int>(), c["s"].is_null() ? 1.0 : c["s"].get<double>());
    const CellOutcomes* cell = report.Find(key);
    ASSERT_NE(cell, nullptr) << key.ToString();
    EXPECT_EQ(c["episodes"], cell->Episodes());
    EXPECT_EQ(c["successes"], cell->Successes());
    EXPECT_EQ(c["mean"].get<double>(), cell->Rate().mean);
    EXPECT_EQ(c["std"].get<double>(), cell->Rate().std);
    for (const json& ps : c["per_seed"]) {
      EXPECT_EQ(ps["success_rate"].get<double>(), cell->SeedRate(ps["seed"].get<int64_t>()));
      EXPECT_EQ(ps["episodes"], cell->SeedEpisodes(ps["seed"].get<int64_t>()));
    }
    if (c["method"] != "prism_mppi") continue;
    const CellOutcomes* base = report.Find(CellKey::Make("pusht", "mppi", 8));
    ASSERT_NE(base, nullptr);
    const Comparison cmp = Compare(*cell, *base);
    const json& r = c["comparison"];
    EXPECT_EQ(r["mcnemar"]["matched_episodes"], cmp.episodes);
    EXPECT_EQ(r["mcnemar"]["cell_only_successes"], cmp.mcnemar.b);
    EXPECT_EQ(r["mcnemar"]["baseline_only_successes"], cmp.mcnemar.c);
    EXPECT_EQ(r["mcnemar"]["p_value"].get<double>(), cmp.mcnemar.p_value);
    EXPECT_EQ(r["paired_t"]["matched_seeds"], cmp.seeds);
    ASSERT_TRUE(cmp.t.has_value());
    EXPECT_EQ(r["paired_t"]["mean_diff"].get<double>(), cmp.t->mean_diff);
    EXPECT_NEAR(r["paired_t"]["mean_diff"].get<double>(), cmp.diff, 1e-12);
    EXPECT_EQ(r["paired_t"]["p_value"].get<double>(), cmp.t->p_value);
    partial_pairs = cmp.episodes < cell->Episodes() || cmp.episodes < base->Episodes();
  }
  EXPECT_TRUE(partial_pairs) << "the cancelled sweep should leave episodes without a partner";
}

}  // namespace
}  // namespace prism::experiments
