// prism reproduce: run the paper's experiments (bench/sweeps/*.json) on a server and write
// docs/REPRODUCTION.md (tables beside the paper's, paired statistics, plots, claims).
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/contract/job_spec.h"
#include "common/util/build_commit.h"
#include "common/util/file_io.h"
#include "experiments/experiment_file.h"
#include "experiments/latency.h"
#include "experiments/local_cluster.h"
#include "experiments/provenance.h"
#include "experiments/reproduction_report.h"
#include "experiments/sweep_runner.h"

namespace prism::cli {
namespace {

namespace ex = prism::experiments;
using nlohmann::json;

struct ReproduceArgs {
  std::string server, token_file, only, sweeps_dir = "bench/sweeps", paper = "bench/paper-numbers.json",
                                        out = "docs/REPRODUCTION.md", db = "var/reproduce.db", models_dir = "models",
                                        data_dir = "data", from, protocol, beside;
  int episodes = 0, workers = 0, eval_episodes = 200, train_episodes = 0;
  double timeout_s = 0;
  bool no_bench = false, json = false, quiet = false, verbose = false, fresh = false;
  std::string command_line;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism reproduce: " << msg << "\n";
  return code;
}

int RunReproduce(const ReproduceArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!a.verbose) spdlog::set_level(spdlog::level::warn);
  auto experiments = ex::LoadExperiments(a.sweeps_dir, a.only);
  if (!experiments.ok()) return Fail(experiments.status().message());
  auto paper = ReadJsonFile(a.paper);
  if (!paper.ok()) return Fail("--paper: " + paper.status().message());

  // --protocol: a mode name or JSON switches, merged into every sweep's own "protocol" (the file's fields
  // win over the mode's preset, as in a sweep; a JSON flag's fields win over the file's).
  auto parsed_flag = ParseProtocolFlag(a.protocol);  // checked: it applies
  if (!parsed_flag.ok()) return Fail(parsed_flag.status().message());
  contract::EvalProtocol protocol;
  (void)protocol.ApplyJson(*parsed_flag);
  // Empty: the sweep files run as they are (plain heldout changes nothing).
  json protocol_flag = *parsed_flag == json{{"mode", "heldout"}} ? json::object() : *parsed_flag;
  std::unique_ptr<prism::OutcomeTable> beside;
  if (!a.beside.empty()) {
    auto j = ReadJsonFile(a.beside);
    if (!j.ok()) return Fail("--beside: " + j.status().message());
    auto t = prism::OutcomeTable::FromJson(*j);
    if (!t.ok()) return Fail("--beside '" + a.beside + "': " + t.status().message());
    beside = std::make_unique<prism::OutcomeTable>(std::move(*t));
  }

  const std::string out_dir = std::filesystem::path(a.out).parent_path().string();

  json run = {{"commit", prism::BuildCommit()}, {"date", ex::UtcNow()}, {"machine", ex::MachineDescription()},
              {"command", a.command_line}, {"experiments", json::array()}, {"episodes", a.episodes > 0 ? json(a.episodes) : json(50)}};
  json models = json::object();
  for (const std::string& task : contract::TaskNames()) models[task] = ex::ModelDigest(a.models_dir + "/" + task);
  run["models"] = models;
  if (protocol.Mode() != "heldout") run["protocol"] = protocol.ToJson();
  for (const auto& e : *experiments) run["experiments"].push_back(e.name);

  prism::OutcomeTable outcomes;
  if (!a.from.empty()) {
    auto j = ReadJsonFile(a.from);
    if (!j.ok()) return Fail("--from: " + j.status().message());
    auto t = prism::OutcomeTable::FromJson(*j);
    if (!t.ok()) return Fail("--from '" + a.from + "': " + t.status().message());
    outcomes = std::move(*t);
    const auto from_dir = std::filesystem::path(a.from).parent_path();
    auto saved = ReadJsonFile((from_dir.empty() ? std::string(".") : from_dir.string()) + "/run.json");
    if (saved.ok()) run = *saved;  // keep the provenance of the run that produced the outcomes
    // The outcomes' protocol is the saved run's; a --protocol that says otherwise is a mistake.
    contract::EvalProtocol saved_protocol;
    if (run.contains("protocol")) {
      if (Status st = saved_protocol.ApplyJson(run["protocol"]); !st.ok()) return Fail("--from run.json: " + st.message());
    }
    if (!a.protocol.empty() && (saved_protocol.Mode() != protocol.Mode() || !saved_protocol.SwitchesEqual(protocol)))
      return Fail("--protocol " + a.protocol + " contradicts the saved run's protocol (" + saved_protocol.Mode() +
                  "); leave --protocol out with --from");
    protocol = saved_protocol;
  } else {
    std::vector<ex::SweepRun> runs;
    // Stored sweeps are reused only for the same code (this binary's digest), models and evaluation set;
    // --fresh adds the time, so everything runs again.
    const std::string code = ex::ExecutableDigest();  // hashes the binary: once
    std::string tag = std::string(" @") + prism::BuildCommit() + " code:" + code + " models pusht:" +
                      models["pusht"].get<std::string>() + " cube:" + models["cube"].get<std::string>() +
                      " eval:" + std::to_string(a.eval_episodes);
    if (protocol.Mode() != "heldout") tag += " protocol:" + protocol.Mode();  // the spec itself carries the switches
    if (protocol.pairs == contract::PairSource::kTrainSet)
      tag += " train:" + (a.train_episodes > 0 ? std::to_string(a.train_episodes) : std::string("default"));
    if (a.fresh) tag += " " + ex::UtcNow();
    run["code"] = code;
    for (const auto& e : *experiments)
      for (const json& s : e.sweeps) {
        ex::SweepRun r;
        r.spec = s;
        if (a.episodes > 0) r.spec["episodes"] = a.episodes;
        if (!protocol_flag.empty()) {
          json p = r.spec.contains("protocol") ? r.spec["protocol"] : json::object();
          if (protocol_flag.contains("mode")) p["mode"] = protocol_flag["mode"];
          for (const auto& [k, v] : protocol_flag.items())
            if (k != "mode") p[k] = v;
          r.spec["protocol"] = p;
        }
        r.spec["name"] = s["name"].get<std::string>() + tag;
        r.variant = ex::PlannerVariant(s);
        runs.push_back(r);
      }
    ex::LocalClusterOptions lo = ex::MakeLocalClusterOptions(a.db, a.workers, a.models_dir, a.data_dir, a.eval_episodes);
    lo.assets.train_episodes = a.train_episodes;
    const std::string token = ReadTokenFile(a.token_file, "PRISM_SUBMIT_TOKEN");
    auto target = ex::OpenSweepTarget(a.server, token, lo);
    if (!target.ok()) return Fail(target.status().message());
    if (!a.quiet)
      std::cerr << "prism reproduce: " << runs.size() << " sweeps from " << experiments->size() << " experiment files on "
                << (a.server.empty() ? "an embedded server with " + std::to_string(lo.workers) + " workers (" + a.db + ")" : a.server)
                << "\n";
    ex::WaitOptions wo;
    wo.progress = !a.quiet;
    wo.timeout_s = a.timeout_s;
    auto done = ex::RunSweeps(*target->client, runs, wo);
    if (!done.ok())
      return Fail(done.status().message() + "\n  (a failed or cancelled sweep is answered again for the same spec: fix the cause and "
                  "re-run with --fresh)", 1);
    target->cluster.reset();  // stop the embedded workers before timing plan calls
    outcomes = std::move(done->outcomes);
    bool reused = false;
    long total = 0, cells = 0;
    for (const auto& s : done->sweeps) {
      reused |= !s.value("created", true);
      total += s.value("episodes", 0L);
      cells += s.value("cells", 0L);
    }
    run["cells_total"] = cells;
    run["sweeps"] = done->sweeps;
    run["sweeps_seconds"] = done->seconds;
    run["reused"] = reused;
    run["episodes_total"] = total;
    run["workers"] = a.server.empty() ? lo.workers : 0;
    run["server"] = a.server.empty() ? "embedded" : a.server;
    if (!a.no_bench) {
      if (!a.quiet) std::cerr << "prism reproduce: timing plan calls (prism bench plan, K = 128)\n";
      auto bench = ex::BenchPlanLatency(a.models_dir, contract::TaskNames());
      if (!bench.ok()) return Fail("plan benchmark: " + bench.status().message(), 1);
      run["plan_bench"] = *bench;
    }
    run["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  // The default protocol's files keep their place; another protocol's go to reproduction-<mode>/.
  const std::string plots_rel = protocol.Mode() == "heldout" ? "reproduction" : "reproduction-" + protocol.Mode();
  const std::string data_dir = (out_dir.empty() ? std::string(".") : out_dir) + "/" + plots_rel;
  ex::ReportInputs in;
  in.outcomes = &outcomes;
  in.paper = *paper;
  in.run = run;
  in.plots_dir = plots_rel;
  if (beside) {
    in.other_protocol = beside.get();
    in.other_protocol_name = protocol.Mode() == "heldout" ? "reference" : "heldout";
  }
  {
    std::ifstream notes(data_dir + "/notes.md");  // optional, written by people
    std::stringstream ss;
    ss << notes.rdbuf();
    in.notes = ss.str();
  }
  const ex::Report rep = ex::BuildReproductionReport(in);
  if (Status s = WriteFileAtomic(a.out, rep.markdown); !s.ok()) return Fail(s.message(), 1);
  for (const auto& [rel, text] : rep.files)
    if (Status s = WriteFileAtomic((out_dir.empty() ? std::string(".") : out_dir) + "/" + rel, text); !s.ok()) return Fail(s.message(), 1);
  if (a.from.empty()) {
    if (Status s = WriteFileAtomic(data_dir + "/outcomes.json", outcomes.ToJson().dump() + "\n"); !s.ok()) return Fail(s.message(), 1);
    if (Status s = WriteFileAtomic(data_dir + "/run.json", run.dump(2) + "\n"); !s.ok()) return Fail(s.message(), 1);
  }
  if (a.json) {
    std::cout << json({{"out", a.out}, {"run", run}, {"claims", rep.claims}}).dump(2) << "\n";
  } else if (!a.quiet) {
    std::cerr << "prism reproduce: wrote " << a.out << " (+ " << rep.files.size() << " plots in " << data_dir << ")\n";
    for (const auto& c : rep.claims) std::cout << "  [" << c["verdict"].get<std::string>() << "] " << c["claim"].get<std::string>() << "\n";
  }
  return 0;
}

}  // namespace

void RegisterReproduce(CLI::App& app) {
  auto a = std::make_shared<ReproduceArgs>();
  auto* c = app.add_subcommand("reproduce",
                               "Run the paper's experiments (bench/sweeps/*.json) as sweeps and write docs/REPRODUCTION.md");
  c->footer(
      "Without --server, starts an embedded prism-server (SQLite file --db) and --workers in-process workers; an\n"
      "interrupted run resumes from --db (same commit and models => the same sweeps). Writes the document, its\n"
      "SVG plots, outcomes.json (every episode's outcome) and run.json next to it. --from OUTCOMES rebuilds the\n"
      "document from a saved outcomes.json without running anything.");
  c->add_option("--server", a->server, "URL of a running prism-server (default: start an embedded one)");
  c->add_option("--token-file", a->token_file, "file holding the submitter token (default: $PRISM_SUBMIT_TOKEN)");
  c->add_option("--only", a->only, "comma-separated experiment names (main, variance, planner, prior_scale, sigma_floor)");
  c->add_option("--episodes", a->episodes, "episodes per seed in every sweep (default: the files', 50)")->check(CLI::Range(1, 100000));
  c->add_option("--sweeps", a->sweeps_dir, "directory of experiment files")->capture_default_str();
  c->add_option("--paper", a->paper, "the paper's numbers")->capture_default_str();
  c->add_option("--out", a->out, "the document to write")->capture_default_str();
  c->add_option("--db", a->db, "embedded server: SQLite file")->capture_default_str();
  c->add_option("--workers", a->workers, "embedded server: in-process workers (default: one per core)")->check(CLI::Range(1, 256));
  c->add_option("--models-dir", a->models_dir, "embedded workers: models root (<dir>/<task>/)")->capture_default_str();
  c->add_option("--data-dir", a->data_dir, "embedded workers: evaluation sets (<dir>/<task>-eval.h5, made if missing)")
      ->capture_default_str();
  c->add_option("--eval-episodes", a->eval_episodes, "episodes of an evaluation set made here (seed 1000)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  c->add_option("--train-episodes", a->train_episodes,
                "episodes of a training set made here for the reference protocol's pairs (seed 0; 0: the shipped "
                "models' sets: pusht 8500 (recipe v2), cube 5000 (v2); ShippedDataSets in common/dataset/collect.h)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  c->add_option("--from", a->from, "rebuild the document from this outcomes.json instead of running");
  c->add_option("--protocol", a->protocol, std::string(kProtocolFlagHelp) +
                                               "; another protocol than heldout writes its plots and outcomes to "
                                               "reproduction-<mode>/ next to --out");
  c->add_option("--beside", a->beside,
                "outcomes.json of the same suite under the other protocol: the main table shows both "
                "(e.g. docs/reproduction-reference/outcomes.json)");
  c->add_option("--timeout", a->timeout_s, "give up after this many seconds (0: never)");
  c->add_flag("--fresh", a->fresh, "run every sweep again instead of reusing stored ones");
  c->add_flag("--no-bench", a->no_bench, "skip the plan-call benchmark");
  c->add_flag("--json", a->json, "print the run and the claims as JSON on stdout");
  c->add_flag("--quiet", a->quiet, "no progress output");
  c->add_flag("--verbose", a->verbose, "log the embedded server's and workers' events");
  c->callback([a, c] {
    a->command_line = "prism reproduce";
    for (const auto* o : c->get_options())
      if (o->count() > 0 && o->get_name() != "--help") {
        a->command_line += " " + o->get_name();
        if (o->get_expected_min() > 0) a->command_line += " " + o->as<std::string>();
      }
    try {
      SetExitCode(RunReproduce(*a));
    } catch (const std::exception& e) {  // a malformed file that slipped past the checks: still exit 2, say why
      SetExitCode(Fail(std::string("unexpected input: ") + e.what()));
    }
  });
}

}  // namespace prism::cli
