// prism eval: run evaluation episodes in-process (see common/evaluation/evaluation.h).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/dataset/collect.h"
#include "common/evaluation/evaluation.h"
#include "common/util/progress.h"
#include "common/util/subprocess.h"

namespace prism::cli {
namespace {

struct EvalArgs {
  std::string task, method = "prism_mppi", models, data, planner_json, protocol_json, task_options_json;
  int k = 128, episodes = 50, first = 0, threads = 1, processes = 1;
  uint64_t seed = 0;
  double s = -1;
  bool json = false, quiet = false;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism eval: " << msg << "\n";
  return code;
}

// --processes N: N helper processes, helper p running `prism eval` on one thread over the p-th contiguous slice
// of the episodes (episode i depends only on (seed, i), so the records are those of one process); the records are
// merged in episode order and the means recomputed as RunEvaluation computes them.
StatusOr<EvalResult> RunInProcesses(const EvalArgs& a, const EvalOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = std::min(a.processes, o.episodes);
  std::vector<std::unique_ptr<Subprocess>> helpers;
  std::vector<int> firsts, counts;
  for (int p = 0; p < n; ++p) {
    const int begin = o.episodes * p / n, end = o.episodes * (p + 1) / n;
    firsts.push_back(o.first_episode + begin), counts.push_back(end - begin);
    std::vector<std::string> argv = {SelfExecutable(), "eval", "--task", a.task, "--method", a.method, "--K",
                                     std::to_string(a.k), "--seed", std::to_string(a.seed), "--episodes",
                                     std::to_string(counts.back()), "--first-episode", std::to_string(firsts.back()),
                                     "--threads", "1", "--json", "--quiet"};
    for (const auto& [flag, value] : {std::pair<const char*, const std::string&>{"--models", a.models}, {"--data", a.data},
                                      {"--planner", a.planner_json}, {"--protocol", a.protocol_json},
                                      {"--task-options", a.task_options_json}})
      if (!value.empty()) argv.insert(argv.end(), {flag, value});
    if (a.s > 0) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.17g", a.s);
      argv.insert(argv.end(), {"--s", buf});
    }
    PRISM_ASSIGN_OR_RETURN(auto h, Subprocess::Spawn(argv, 1, &StartingEnvironment()));
    helpers.push_back(std::move(h));
  }
  ProgressBar bar("eval " + a.task + " " + a.method + " (" + std::to_string(n) + " processes)", o.episodes, o.progress);
  EvalResult result;
  int done = 0;
  for (int p = 0; p < n; ++p) {
    const std::string where = "eval helper " + std::to_string(p) + " (episodes " + std::to_string(firsts[p]) + "-" +
                              std::to_string(firsts[p] + counts[p] - 1) + ")";
    auto out = ReadAll(helpers[p]->read_fd());
    Status exit = helpers[p]->Wait();
    if (!exit.ok()) return Status(StatusCode::kUnavailable, where + " " + exit.message());
    if (!out.ok()) return out.status().WithContext(where);
    const auto j = nlohmann::json::parse(*out, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("episodes") || !j["episodes"].is_array() ||
        static_cast<int>(j["episodes"].size()) != counts[p])
      return DataLoss(where + ": not the JSON of " + std::to_string(counts[p]) + " episodes");
    for (size_t i = 0; i < j["episodes"].size(); ++i) {
      PRISM_ASSIGN_OR_RETURN(auto r, EpisodeRecord::FromJson(j["episodes"][i], where + " episodes[" + std::to_string(i) + "]"));
      if (r.episode != firsts[p] + static_cast<int>(i)) return DataLoss(where + ": episodes out of order");
      result.records.push_back(r);
    }
    done += counts[p];
    bar.Update(done);
  }
  int ok = 0, calls = 0;
  double ms = 0;
  for (const auto& r : result.records) {
    ok += r.success;
    calls += r.plan_calls;
    ms += r.ms_per_plan * r.plan_calls;
  }
  result.success_rate = static_cast<double>(ok) / o.episodes;
  result.ms_per_plan_mean = calls ? ms / calls : 0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.Finish("success rate " + std::to_string(result.success_rate));
  return result;
}

int RunEval(const EvalArgs& a) {
  EvalOptions o;
  o.task = a.task;
  if (Status st = ParseMethodAndPlanner(a.method, a.planner_json, &o.method, &o.planner); !st.ok()) return Fail(st.message());
  if (Status st = ApplyProtocolFlag(a.protocol_json, &o.protocol); !st.ok()) return Fail(st.message());
  auto task_options = ParseJsonArg("--task-options", a.task_options_json);
  if (!task_options.ok()) return Fail(task_options.status().message());
  o.task_options = *task_options;
  o.planner.samples = a.k;
  if (a.s > 0) o.planner.prior_scale = static_cast<float>(a.s);
  o.seed = a.seed;
  o.episodes = a.episodes;
  o.first_episode = a.first;
  o.threads = a.threads;
  o.progress = !a.quiet;
  // The pair set: the evaluation set, or under protocol.pairs = "train" the models' training set.
  const bool train_pairs = o.protocol.pairs == contract::PairSource::kTrainSet;
  const std::string data_path = a.data.empty() ? "data/" + PairSetFile(a.task, o.protocol) : a.data;
  auto data = EpisodeDataset::Open(data_path);
  if (!data.ok())
    return Fail(data.status().message() + "\n  " +
                    (train_pairs ? "the protocol draws pairs from the shipped models' training set; " : "") +
                    "make it with: " + ShippedDataSets(a.task).CollectCommand(a.task, train_pairs, data_path) +
                    " (or pass --data)",
                1);
  ModelBundle models;
  if (!MethodIsOracle(o.method)) {
    const std::string dir = a.models.empty() ? "models/" + a.task : a.models;
    auto b = ModelBundle::LoadFor(dir, o.method);
    if (!b.ok()) return Fail(b.status().ToString(), 1);
    models = *b;
  }
  auto r = a.processes > 1 ? RunInProcesses(a, o) : RunEvaluation(o, **data, models);
  if (!r.ok()) return Fail(r.status().ToString(), 1);
  nlohmann::json j = r->ToJson();
  j["task"] = a.task;
  j["method"] = a.method;
  j["K"] = o.planner.samples;
  j["s"] = o.planner.prior_scale;
  j["seed"] = o.seed;
  j["first_episode"] = o.first_episode;
  j["data"] = data_path;
  j["planner"] = o.planner.ToJson();
  j["protocol"] = o.protocol.ToJson();
  if (auto t = MakeTask(o.task, o.task_options); t.ok()) j["task_options"] = (*t)->options();
  j["threads"] = o.threads;
  j["processes"] = a.processes;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s %s K=%d seed=%llu: success %.1f%% over %d episodes, %.1f ms per plan call, %.1f s\n",
                a.task.c_str(), a.method.c_str(), o.planner.samples, static_cast<unsigned long long>(o.seed),
                100 * r->success_rate, o.episodes, r->ms_per_plan_mean, r->seconds);
  }
  return 0;
}

}  // namespace

void RegisterEval(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "Run evaluation episodes of one method in-process and report success");
  cmd->add_option("--task", a->task, "pusht or cube")->required();
  cmd->add_option("--method", a->method, "bc, dp, mppi, mppi_warm, prism_mppi, prism_cem, cem, oracle_mppi, oracle_cem");
  cmd->add_option("--K", a->k, "candidates per iteration")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--seed", a->seed, "evaluation seed: picks the start/goal pairs and the planner's noise");
  cmd->add_option("--episodes", a->episodes, "episodes of this seed")->check(CLI::Range(1, 100000));
  cmd->add_option("--first-episode", a->first, "index of the first episode (to split a seed into batches)")->check(CLI::Range(0, 100000));
  cmd->add_option("--models", a->models, "directory with wm.safetensors and prior.safetensors (default models/<task>)");
  cmd->add_option("--data", a->data,
                  "the set start/goal pairs come from (default data/<task>-eval.h5; under protocol pairs \"train\", "
                  "as --protocol reference, data/<task>-train.h5)");
  cmd->add_option("--s", a->s, "prior scale s (default 1)")->check(CLI::PositiveNumber);
  cmd->add_option("--planner", a->planner_json, "planner overrides as JSON, e.g. '{\"iterations\": 10}'");
  cmd->add_option("--protocol", a->protocol_json, std::string(kProtocolFlagHelp) + "; also goal_offset, budget");
  cmd->add_option("--task-options", a->task_options_json,
                  "simulator options as JSON (pusht: friction, clip_actions; default the reference's: 0, false)");
  cmd->add_option("--threads", a->threads, "episodes in parallel (results do not depend on it)")->check(CLI::Range(1, 256));
  cmd->add_option("--processes", a->processes,
                  "helper processes, one thread each, over contiguous slices of the episodes (results do not depend on "
                  "it; for cube, whose GL rendering does not scale across threads of one process)")
      ->check(CLI::Range(1, 256))
      ->excludes(cmd->get_option("--threads"));
  cmd->add_flag("--json", a->json, "print JSON with per-episode records");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunEval(*a)); });
}

}  // namespace prism::cli
