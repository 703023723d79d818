// prism nightly: run the pinned nightly sweep and the plan-call benchmark, compare with the
// stored baseline, and exit non-zero only on a statistically significant regression.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <thread>

#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "common/util/build_commit.h"
#include "common/util/file_io.h"
#include "experiments/experiment_file.h"
#include "experiments/latency.h"
#include "experiments/local_cluster.h"
#include "experiments/nightly.h"
#include "experiments/provenance.h"
#include "experiments/sweep_runner.h"

namespace prism::cli {
namespace {

namespace ex = prism::experiments;
using nlohmann::json;

struct NightlyArgs {
  std::string spec = "bench/nightly.json", baseline = "bench/baseline.json", server, token_file, planner_json,
              db = "var/nightly.db", models_dir = "models", data_dir = "data", history = "var/nightly";
  int workers = 0, eval_episodes = 200;
  double alpha = 0.05, latency_margin = 0.5, timeout_s = 0;
  bool update = false, no_latency = false, no_bonferroni = false, json = false, quiet = false, verbose = false;
};

// Exit codes: 0 no regression (or baseline recorded), 1 a significant regression, 2 an error.
int Fail(const std::string& msg) {
  std::cerr << "prism nightly: " << msg << "\n";
  return 2;
}

int RunNightly(const NightlyArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.verbose) spdlog::set_level(spdlog::level::warn);
  auto exp = ex::LoadExperiment(a.spec);
  if (!exp.ok()) return Fail(exp.status().message());
  json override_planner = json::object();
  if (!a.planner_json.empty()) {
    override_planner = json::parse(a.planner_json, nullptr, false);
    if (override_planner.is_discarded() || !override_planner.is_object())
      return Fail("--planner must be a JSON object of planner settings, e.g. '{\"iterations\": 10}'");
  }
  json baseline;
  if (!a.update) {
    auto b = ReadJsonFile(a.baseline);
    if (!b.ok()) return Fail("--baseline: " + b.status().message() + " (record one with --update-baseline)");
    baseline = *b;
  }

  std::set<std::string> tasks;
  std::vector<ex::SweepRun> runs;
  json models = json::object();
  for (const json& s : exp->sweeps)
    for (const auto& t : ex::SweepTasks(s)) tasks.insert(t);
  // Every nightly runs fresh sweeps: the name carries the time (never a stored result), the code
  // digest of this binary and the models' digests (for people reading the server's sweep list).
  const std::string code = ex::ExecutableDigest();  // hashes the binary: once
  std::string tag = " @" + ex::UtcNow() + " code:" + code;
  for (const auto& task : tasks) {
    models[task] = ex::ModelDigest(a.models_dir + "/" + task);
    tag += " " + task + ":" + models[task].get<std::string>();
  }
  for (const json& s : exp->sweeps) {
    ex::SweepRun r;
    r.spec = s;
    if (!override_planner.empty()) {
      if (!r.spec.contains("planner")) r.spec["planner"] = json::object();
      r.spec["planner"].update(override_planner);
    }
    r.spec["name"] = s["name"].get<std::string>() + tag;
    r.variant = s["name"].get<std::string>();  // cells are matched with the baseline by the pinned sweep's name
    runs.push_back(r);
  }
  const ex::LocalClusterOptions lo =
      ex::MakeLocalClusterOptions(a.db, a.workers, a.models_dir, a.data_dir, a.eval_episodes);
  const std::string token = ReadTokenFile(a.token_file, "PRISM_SUBMIT_TOKEN");
  json latency = json::object();
  prism::OutcomeTable outcomes;
  double sweep_seconds = 0;
  {
    auto target = ex::OpenSweepTarget(a.server, token, lo);
    if (!target.ok()) return Fail(target.status().message());
    ex::WaitOptions wo;
    wo.progress = !a.quiet;
    wo.timeout_s = a.timeout_s;
    auto done = ex::RunSweeps(*target->client, runs, wo);
    if (!done.ok()) return Fail(done.status().message());
    for (const auto& sw : done->sweeps)
      if (!sw.value("created", true))
        return Fail("the server answered an existing sweep for '" + sw.value("name", "") + "': refusing to compare stored results");
    outcomes = std::move(done->outcomes);
    sweep_seconds = done->seconds;
  }
  if (!a.no_latency) {
    auto b = ex::BenchPlanLatency(a.models_dir, std::vector<std::string>(tasks.begin(), tasks.end()));
    if (!b.ok()) return Fail("plan benchmark: " + b.status().message());
    latency = *b;
  }
  const json provenance = {{"created", ex::UtcNow()}, {"commit", prism::BuildCommit()}, {"code", code},
                           {"machine", ex::MachineDescription()}, {"spec", a.spec}, {"planner_override", override_planner}, {"models", models},
                           {"sweep_seconds", sweep_seconds}};
  if (a.update) {
    if (Status s = WriteFileAtomic(a.baseline, ex::MakeBaseline(outcomes, latency, provenance).dump(1) + "\n"); !s.ok())
      return Fail(s.message());
    if (a.json) std::cout << json({{"baseline", a.baseline}, {"cells", outcomes.cells().size()}, {"latency", latency}}).dump(2) << "\n";
    else if (!a.quiet)
      std::cerr << "prism nightly: recorded a new baseline in " << a.baseline << " (" << outcomes.cells().size() << " cells)\n";
    return 0;
  }
  ex::NightlyThresholds th;
  th.alpha = a.alpha;
  th.bonferroni = !a.no_bonferroni;
  th.latency_margin = a.latency_margin;
  auto cmp = ex::CompareWithBaseline(baseline, outcomes, a.no_latency ? json::object() : latency, th);
  if (!cmp.ok()) return Fail(cmp.status().message());
  json report = cmp->report;
  report["run"] = provenance;
  report["run"]["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string stamp = ex::UtcNow();
  for (char& c : stamp)
    if (c == ':') c = '-';
  const std::string file = a.history + "/" + stamp + "-" + prism::BuildCommit() + ".json";
  if (Status s = WriteFileAtomic(file, report.dump(2) + "\n"); !s.ok()) return Fail(s.message());
  const json line = {{"time", provenance["created"]}, {"commit", prism::BuildCommit()}, {"regression", cmp->regression},
                     {"regressions", report["regressions"]}, {"report", file}};
  if (Status s = AppendToFile(a.history + "/history.jsonl", line.dump() + "\n"); !s.ok()) return Fail(s.message());
  if (a.json) {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << cmp->table;
    if (cmp->regression) {
      std::cout << "\nREGRESSION:\n";
      for (const auto& r : report["regressions"]) std::cout << "  " << r.get<std::string>() << "\n";
    } else {
      std::cout << "\nno significant regression against " << a.baseline << "\n";
    }
    std::cout << "report: " << file << "\n";
  }
  return cmp->regression ? 1 : 0;
}

}  // namespace

void RegisterNightly(CLI::App& app) {
  auto a = std::make_shared<NightlyArgs>();
  auto* c = app.add_subcommand("nightly", "Regression check: a pinned sweep + plan-call latency against a stored baseline");
  c->footer(
      "Exit status: 0 no significant regression (or a baseline recorded), 1 a significant regression (the cells\n"
      "and sizes are printed), 2 an error. Every run writes <history>/<time>-<commit>.json and appends a line to\n"
      "<history>/history.jsonl. Without --server it starts an embedded server (--db) with --workers workers.");
  c->add_option("--spec", a->spec, "the pinned sweep (an experiment file)")->capture_default_str();
  c->add_option("--baseline", a->baseline, "the stored baseline")->capture_default_str();
  c->add_flag("--update-baseline", a->update, "run and record a new baseline (deliberately) instead of comparing");
  c->add_option("--server", a->server, "URL of a running prism-server (default: start an embedded one)");
  c->add_option("--token-file", a->token_file, "file holding the submitter token (default: $PRISM_SUBMIT_TOKEN)");
  c->add_option("--planner", a->planner_json, "planner settings applied on top of every sweep, as JSON (what-if / testing)");
  c->add_option("--db", a->db, "embedded server: SQLite file")->capture_default_str();
  c->add_option("--workers", a->workers, "embedded server: in-process workers (default: one per core)")->check(CLI::Range(1, 256));
  c->add_option("--models-dir", a->models_dir, "models root (<dir>/<task>/)")->capture_default_str();
  c->add_option("--data-dir", a->data_dir, "evaluation sets (<dir>/<task>-eval.h5, made if missing)")->capture_default_str();
  c->add_option("--eval-episodes", a->eval_episodes, "episodes of an evaluation set made here (seed 1000)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--history", a->history, "directory of the per-run reports and history.jsonl")->capture_default_str();
  c->add_option("--alpha", a->alpha, "significance level (split over the cells unless --no-bonferroni)")->capture_default_str();
  c->add_flag("--no-bonferroni", a->no_bonferroni, "test every cell at --alpha");
  c->add_option("--latency-margin", a->latency_margin, "a latency regression is a median above baseline x (1 + margin)")
      ->capture_default_str();
  c->add_flag("--no-latency", a->no_latency, "skip the plan-call benchmark");
  c->add_option("--timeout", a->timeout_s, "give up after this many seconds (0: never)");
  c->add_flag("--json", a->json, "print the report as JSON on stdout");
  c->add_flag("--quiet", a->quiet, "no progress output");
  c->add_flag("--verbose", a->verbose, "log the embedded server's and workers' events");
  c->callback([a] {
    try {
      SetExitCode(RunNightly(*a));
    } catch (const std::exception& e) {  // a malformed file that slipped past the checks: still exit 2, say why
      SetExitCode(Fail(std::string("unexpected input: ") + e.what()));
    }
  });
}

}  // namespace prism::cli
