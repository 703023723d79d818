// The planner's own data (aggregation rounds, Ross & Bagnell 2012; "online world
// modeling"): run a planner with the current world model in the true simulator from
// start/goal pairs of the *training* set and record every executed step as a dataset,
// so the next stage-2 fine-tune sees the action sequences the planner really picks
// (the ones it exploits a model on).
//
// Episodes follow the evaluation protocol exactly (protocol.h: goal 25 steps ahead,
// budget 50, latched success ends the episode), with the pairs drawn by
// ChooseStartGoals(source, protocol, seed, episodes) from the source set. Episode i is
// a pure function of (seed, i), so the file is identical for any thread count. The
// output is an ordinary prism-episodes-v1 file (readable by every trainer); its
// attributes name the source, method, K, models digest and the planner's success
// rate, and "expert_success" per episode is the planner's success.
#pragma once

#include <atomic>
#include <string>

#include <nlohmann/json.hpp>

#include "common/evaluation/evaluation.h"

namespace prism {

struct PlannerDataOptions {
  EvalOptions eval;          // task, task_options, method, planner, protocol, seed, episodes, threads, progress
  std::string out;           // output .h5 (written as <out>.tmp, renamed when complete)
  std::string models_digest;  // recorded in the attributes (may be empty)
  const std::atomic<bool>* cancel = nullptr;  // set to stop early (no file is written)
};

struct PlannerDataSummary {
  int episodes = 0;
  int64_t frames = 0;
  double success_rate = 0;
  double seconds = 0;
  nlohmann::json ToJson() const {
    return {{"episodes", episodes}, {"frames", frames}, {"success_rate", success_rate}, {"seconds", seconds}};
  }
};

// `source` is the training set the pairs come from (and whose image size the frames get).
StatusOr<PlannerDataSummary> CollectPlannerData(const PlannerDataOptions& options, const EpisodeDataset& source,
                                                const ModelBundle& models);

}  // namespace prism
