// prism eval: run evaluation episodes in-process (see common/evaluation/evaluation.h).
#include <iostream>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/dataset/collect.h"
#include "common/evaluation/evaluation.h"

namespace prism::cli {
namespace {

struct EvalArgs {
  std::string task, method = "prism_mppi", models, data, planner_json, protocol_json, task_options_json;
  std::string oracle_cost = "state";
  int k = 128, episodes = 50, first = 0, threads = 1;
  uint64_t seed = 0;
  double s = -1;
  bool json = false, quiet = false, trace_distance = false;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism eval: " << msg << "\n";
  return code;
}

int RunEval(const EvalArgs& a) {
  EvalOptions o;
  o.task = a.task;
  if (a.trace_distance && !a.json) return Fail("--trace-distance needs --json (it adds \"distance_at_plan\" to each episode)");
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
  auto oracle_cost = ParseOracleCost(a.oracle_cost);
  if (!oracle_cost.ok()) return Fail("--oracle-cost: " + oracle_cost.status().message());
  o.oracle_cost = *oracle_cost;
  if (o.oracle_cost != OracleCostKind::kState && !MethodIsOracle(o.method))
    return Fail("--oracle-cost " + a.oracle_cost + " is for the oracles (oracle_mppi, oracle_cem), not " + a.method);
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
  if (!MethodIsOracle(o.method) || o.oracle_cost == OracleCostKind::kEmbedding) {
    const std::string dir = a.models.empty() ? "models/" + a.task : a.models;
    auto b = ModelBundle::LoadFor(dir, o.method);  // an oracle: the world model alone
    if (!b.ok()) return Fail(b.status().ToString(), 1);
    models = *b;
  }
  auto r = RunEvaluation(o, **data, models);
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
  if (MethodIsOracle(o.method)) j["oracle_cost"] = std::string(OracleCostName(o.oracle_cost));
  if (o.oracle_cost == OracleCostKind::kEmbedding) j["models"] = a.models.empty() ? "models/" + a.task : a.models;
  if (a.trace_distance)
    for (size_t i = 0; i < r->records.size(); ++i) j["episodes"][i]["distance_at_plan"] = r->records[i].distance_at_plan;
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
  cmd->add_option("--oracle-cost", a->oracle_cost,
                  "the oracles' cost: state (the task's distance, default) or embedding (the world model's embedding "
                  "distance of the true final frame: the learned cost on the true dynamics, a diagnostic)");
  cmd->add_option("--threads", a->threads, "episodes in parallel (results do not depend on it)")->check(CLI::Range(1, 256));
  cmd->add_flag("--json", a->json, "print JSON with per-episode records");
  cmd->add_flag("--trace-distance", a->trace_distance,
                "with --json: each episode's task distance to the goal before every plan call and at the end "
                "(\"distance_at_plan\"; where in the closed loop it stalls)");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunEval(*a)); });
}

}  // namespace prism::cli
