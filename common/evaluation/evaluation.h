// Running evaluation episodes: the episode runner and a parallel driver.
//
// RunEpisode follows protocol.h exactly: reset, set the start state, render the
// goal image from the goal state, then loop until the budget: observe every
// B steps (rendering only the observations the next plan call reads: policy.h),
// ask the policy for actions when its last plan is used up, step, test success
// (latched; the episode ends at the first success).
// RunEvaluation runs episodes [first_episode, first_episode + episodes) of one
// seed on `threads` threads; records are identical for any thread count because
// episode i depends only on (seed, i).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/contract/episode_record.h"
#include "common/evaluation/protocol.h"
#include "common/nn/model_bundle.h"
#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "common/policy/oracle_policy.h"
#include "common/policy/policy.h"

namespace prism {

// One evaluated episode (common/contract/episode_record.h: the form workers report and the server stores).
using contract::EpisodeRecord;

// Appends the task's current state to `episode` as its next frame: the frame rendered at `image_size` (into
// `scratch`), the observation and simulator states, and `action` (A raw values, the one taken from this frame; null
// for none, stored as NaN, as an episode's last frame).
Status AppendFrame(Task& task, int image_size, const float* action, Episode* episode, Image* scratch);

// With `recording`, every executed step is also stored as a dataset episode (the
// frame rendered at data.image_size(), the raw action, the observation and simulator
// states; the final frame's action NaN), for training on what a planner really did.
Status RunEpisode(Task& task, Policy& policy, const EpisodeDataset& data, const StartGoal& sg,
                  const EvalProtocol& protocol, uint64_t episode_key, EpisodeRecord* out,
                  Episode* recording = nullptr);


struct EvalOptions {
  std::string task;
  // Simulator options for MakeTask (default: the task's defaults, the reference's physics).
  nlohmann::json task_options = nlohmann::json::object();
  Method method = Method::kPrismMppi;
  PlannerConfig planner;
  EvalProtocol protocol;
  uint64_t seed = 0;
  int first_episode = 0;
  int episodes = 50;
  int threads = 1;
  bool progress = false;
  // The oracles' cost (oracle_policy.h): the task's state distance, or the world model's embedding distance on the
  // true dynamics (needs `models`' world model). Other methods must leave it kState.
  OracleCostKind oracle_cost = OracleCostKind::kState;
  // Makes each thread's task; defaults to the registry's MakeTask(task, task_options). Tests inject fakes here.
  std::function<StatusOr<std::unique_ptr<Task>>()> make_task;
  // Checked before each episode starts (from the episode threads: it must be thread-safe); once it returns true,
  // no further episode starts and RunEvaluation returns kUnavailable "interrupted" (episodes already running
  // finish first). Empty: never interrupted. A worker passes its stop flag, so one call runs a whole job.
  std::function<bool()> interrupt;
};

struct EvalResult {
  std::vector<EpisodeRecord> records;
  double success_rate = 0;
  double ms_per_plan_mean = 0;
  double seconds = 0;
  nlohmann::json ToJson() const;
};

// `models` may be empty for the oracles (oracle_mppi, oracle_cem). The oracle's action scaler is fitted on
// the evaluation set's actions.
StatusOr<EvalResult> RunEvaluation(const EvalOptions& options, const EpisodeDataset& data, const ModelBundle& models);

// One task and one policy per thread, made from the options (o.make_task, else MakeTask(task, task_options)).
struct EpisodeWorkers {
  std::vector<std::unique_ptr<Task>> tasks;
  std::vector<std::unique_ptr<Policy>> policies;
};
StatusOr<EpisodeWorkers> MakeEpisodeWorkers(const EvalOptions& options, int threads, const ModelBundle& models,
                                            const ActionScaler& dataset_scaler);

// A fresh policy for one thread. `oracle_cost` is read by the oracles only; kEmbedding elsewhere is an error.
StatusOr<std::unique_ptr<Policy>> MakePolicy(Method method, const PlannerConfig& config, const ModelBundle& models,
                                             const Task& task, const ActionScaler& dataset_scaler,
                                             OracleCostKind oracle_cost = OracleCostKind::kState);

}  // namespace prism
