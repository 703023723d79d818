// prism planner-data: run a planner from training-set pairs and record what it executed
// (common/evaluation/planner_data.h), for the world model's aggregation rounds.
#include <atomic>
#include <csignal>
#include <iostream>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/evaluation/planner_data.h"
#include "experiments/provenance.h"

namespace prism::cli {
namespace {

std::atomic<bool> g_cancel{false};
void OnSignal(int) { g_cancel = true; }

struct PlannerDataArgs {
  std::string task, method = "cem", models, data, out, planner_json, protocol_json, task_options_json;
  int k = 300, episodes = 100, threads = 1;
  uint64_t seed = 0;
  bool json = false, quiet = false;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism planner-data: " << msg << "\n";
  return code;
}

int RunPlannerData(const PlannerDataArgs& a) {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  PlannerDataOptions po;
  EvalOptions& o = po.eval;
  o.task = a.task;
  if (Status st = ParseMethodAndPlanner(a.method, a.planner_json, &o.method, &o.planner); !st.ok()) return Fail(st.message());
  auto task_options = ParseJsonArg("--task-options", a.task_options_json);
  if (!task_options.ok()) return Fail(task_options.status().message());
  o.task_options = *task_options;
  if (Status st = ApplyProtocolFlag(a.protocol_json, &o.protocol); !st.ok()) return Fail(st.message());
  o.planner.samples = a.k;
  o.seed = a.seed;
  o.episodes = a.episodes;
  o.threads = a.threads;
  o.progress = !a.quiet;
  po.out = a.out;
  po.cancel = &g_cancel;
  auto data = EpisodeDataset::Open(a.data);
  if (!data.ok()) return Fail(data.status().message(), 1);
  ModelBundle models;
  std::string dir;
  if (!MethodIsOracle(o.method)) {
    dir = a.models.empty() ? "models/" + a.task : a.models;
    auto b = ModelBundle::LoadFor(dir, o.method);
    if (!b.ok()) return Fail(b.status().ToString(), 1);
    models = *b;
    po.models_digest = experiments::ModelDigest(dir);
  }
  auto r = CollectPlannerData(po, **data, models);
  if (!r.ok()) return Fail(r.status().ToString(), g_cancel ? 130 : 1);
  nlohmann::json j = r->ToJson();
  j["task"] = a.task;
  j["method"] = a.method;
  j["K"] = o.planner.samples;
  j["seed"] = o.seed;
  j["source"] = a.data;
  j["models"] = dir;
  j["out"] = a.out;
  j["protocol"] = o.protocol.ToJson();
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s %s K=%d: %d episodes from %s, %lld frames, planner success %.1f%%, %.0f s -> %s\n", a.task.c_str(),
                a.method.c_str(), o.planner.samples, r->episodes, a.data.c_str(), static_cast<long long>(r->frames),
                100 * r->success_rate, r->seconds, a.out.c_str());
  }
  return 0;
}

}  // namespace

void RegisterPlannerData(CLI::App& app) {
  auto a = std::make_shared<PlannerDataArgs>();
  CLI::App* cmd = app.add_subcommand(
      "planner-data", "Run a planner from training-set start/goal pairs and record every executed step as a dataset");
  cmd->add_option("--task", a->task, "pusht or cube")->required();
  cmd->add_option("--data", a->data, "the TRAINING set the pairs come from (never an evaluation set)")->required();
  cmd->add_option("--out", a->out, "output dataset (.h5)")->required();
  cmd->add_option("--method", a->method, "planning method (default cem)");
  cmd->add_option("--K", a->k, "candidates per iteration (default 300)")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--seed", a->seed, "picks the pairs and the planner's noise (use seeds no evaluation uses)");
  cmd->add_option("--episodes", a->episodes, "episodes to run")->check(CLI::Range(1, 10000000));
  cmd->add_option("--models", a->models, "directory with wm.safetensors (+ prior.safetensors) (default models/<task>)");
  cmd->add_option("--planner", a->planner_json, "planner overrides as JSON");
  cmd->add_option("--protocol", a->protocol_json,
                  std::string(kProtocolFlagHelp) + "; also goal_offset, budget (the pairs come from --data whatever "
                  "\"pairs\" says)");
  cmd->add_option("--task-options", a->task_options_json, "simulator options as JSON (pusht: friction, clip_actions)");
  cmd->add_option("--threads", a->threads, "episodes in parallel (the file does not depend on it)")->check(CLI::Range(1, 256));
  cmd->add_flag("--json", a->json, "print a JSON summary");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunPlannerData(*a)); });
}

}  // namespace prism::cli
