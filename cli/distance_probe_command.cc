// prism distance-probe: which part of the state the encoder's embedding distance weighs
// (common/evaluation/distance_probe.h).
#include <cmath>
#include <iostream>

#include "cli/commands.h"
#include "common/evaluation/distance_probe.h"
#include "common/tasks/cube/cube_task.h"
#include "common/tasks/pusht/pusht_geometry.h"

namespace prism::cli {
namespace {

struct DistanceProbeArgs {
  std::string task, models, wm, data;
  int frames = 4000, goals = 500;
  double match_radius = 0;
  uint64_t seed = 0;
  bool json = false, quiet = false;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism distance-probe: " << msg << "\n";
  return code;
}

int RunDistanceProbe(const DistanceProbeArgs& a) {
  DistanceProbeOptions o;
  o.task = a.task;
  o.frames = a.frames;
  o.goals = a.goals;
  o.seed = a.seed;
  o.progress = !a.quiet;
  if (a.match_radius > 0) {
    o.match_radius = a.match_radius;
  } else if (a.task == "cube") {
    o.match_radius = CubeTask::kSuccessRadius;
  } else if (a.task == "pusht") {
    o.match_radius = pusht::kSuccessDistance;
  } else {
    return Fail("unknown task '" + a.task + "' (pusht, cube)");
  }
  if (a.goals > a.frames) return Fail("--goals (" + std::to_string(a.goals) + ") exceeds --frames (" +
                                      std::to_string(a.frames) + "): the goals are the first of the frames");
  const std::string dir = a.models.empty() ? "models/" + a.task : a.models;
  const std::string wm_path = a.wm.empty() ? dir + "/wm.safetensors" : a.wm;
  auto wm = WorldModel::Load(wm_path);
  if (!wm.ok()) return Fail(wm.status().ToString(), 1);
  const std::string data_path = a.data.empty() ? "data/" + a.task + "-train-v2.h5" : a.data;
  auto data = EpisodeDataset::Open(data_path);
  if (!data.ok()) return Fail(data.status().ToString(), 1);
  auto r = ProbeEmbeddingDistance(o, **data, *wm);
  if (!r.ok()) return Fail(r.status().ToString(), 1);
  nlohmann::json j = r->ToJson();
  j["task"] = a.task;
  j["wm"] = wm_path;
  j["data"] = data_path;
  j["seed"] = a.seed;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("%s, %d frames of %s (seed %llu), %d goals, match radius %g, encoder %s\n", a.task.c_str(), r->frames,
              data_path.c_str(), static_cast<unsigned long long>(a.seed), r->goals, r->match_radius, wm_path.c_str());
  std::printf("  object match before agent match (AUC, 0.5 = neither): %.3f over %d goals\n", r->object_over_agent,
              r->goals_with_both);
  std::printf("  lowest-cost candidate is an object match: %.1f%% of goals (object matches among candidates: %.1f%%)\n",
              100 * r->nearest_object_match, 100 * r->object_match_rate);
  std::printf("  Spearman of the cost with the object's distance %.3f, with the agent's %.3f\n", r->spearman_object,
              r->spearman_agent);
  std::printf("  median cost: object matches %.4g, agent matches %.4g, all candidates %.4g\n",
              r->median_cost_object_match, r->median_cost_agent_match, r->median_cost_all);
  auto profile = [&](const char* what, const std::vector<DistanceBin>& bins) {
    std::printf("  median cost by the %s's distance:", what);
    for (const DistanceBin& b : bins)
      if (std::isinf(b.hi))
        std::printf("  >= %g: %.4g", b.lo, b.median_cost);
      else
        std::printf("  [%g, %g): %.4g", b.lo, b.hi, b.median_cost);
    std::printf("\n");
  };
  profile("object", r->object_profile);
  profile("agent", r->agent_profile);
  return 0;
}

}  // namespace

void RegisterDistanceProbe(CLI::App& app) {
  auto a = std::make_shared<DistanceProbeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "distance-probe",
      "Which part of the state the encoder's embedding distance (the planners' cost) weighs: object or agent");
  cmd->add_option("--task", a->task, "pusht or cube")->required();
  cmd->add_option("--models", a->models, "directory with wm.safetensors (default models/<task>)");
  cmd->add_option("--wm", a->wm, "a world-model file whose encoder is probed (instead of --models DIR/wm.safetensors)");
  cmd->add_option("--data", a->data, "the set whose frames are compared (default data/<task>-train-v2.h5)");
  cmd->add_option("--frames", a->frames, "rows drawn from the set and encoded (default 4000)")->check(CLI::Range(2, 1000000));
  cmd->add_option("--goals", a->goals, "the first N frames are goals, each against the other episodes' frames (default 500)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--match-radius", a->match_radius,
                  "an object or agent match is within this distance (default the task's success radius: cube 0.04 m, "
                  "pusht 20 px)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "picks the rows");
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunDistanceProbe(*a)); });
}

}  // namespace prism::cli
