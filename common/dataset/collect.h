// Collecting expert datasets: run a task's scripted expert for N seeded episodes
// and write every step (pixels, action, state, full simulator state) to HDF5.
//
// Episode e is a pure function of (seed, e): Reset(DeriveKey(seed, e, 0)) and the
// expert's Begin(DeriveKey(seed, e, 1)). Workers take episodes from a counter and
// the writer appends them strictly in episode order, so the file is identical
// for any --workers. It lives here, beside the dataset format, and not in train/,
// because workers may regenerate an evaluation set from its seed.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/tasks/expert.h"
#include "common/util/status.h"

namespace prism {

struct CollectOptions {
  std::string task;
  // The named collection recipe these options came from (ApplyCollectRecipe), recorded as the "recipe"
  // attribute; empty: options set one by one.
  std::string recipe;
  // Simulator options (MakeTask); resolved and recorded in the file's "task_options" attribute.
  nlohmann::json task_options = nlohmann::json::object();
  int episodes = 100;
  uint64_t seed = 0;
  std::string out;
  int image_size = 64;
  int workers = 1;
  // Helper processes instead of threads. processes > 1 starts that many copies of `shard_command` (an argv that
  // runs CollectShard with these same options: `prism collect ARGS` gets "--shard p/N --shard-fd 3" appended);
  // helper p collects episodes p, p + N, p + 2N, ... on one thread and sends each over a pipe, and this process
  // writes them in episode order, so the file is the same as with one worker. It exists for Cube, whose software
  // GL renderer serialises rendering threads within a process (common/tasks/cube/cube_renderer.cc), so threads
  // there keep about 1.2 cores busy. workers must be 1 when processes > 1.
  int processes = 1;
  std::vector<std::string> shard_command;
  std::vector<std::string> shard_environment;  // the helpers' environment; empty: this process's
  int max_steps = 0;          // 0: the task's default (pusht 300, cube 200)
  double action_noise = -1;   // < 0: the task's default (pusht 0.2, cube 0.1: diverse data for the world model)
  double action_noise_max = 0;  // > action_noise: per-episode noise std uniform in [action_noise, action_noise_max]
  double pace = 1.0;            // expert speed factor (ExpertOptions::pace)
  double detour_probability = 0;  // PushT: share of episodes with an intermediate pose (ExpertOptions)
  bool continue_after_goal = false;  // Cube: new targets after each placement, episodes run max_steps
  // A seeded share of the episodes runs with a larger noise, so the world model also sees actions far from the
  // expert's (a planner proposes such actions; a model trained on expert actions alone is exploited by them).
  // Episode e is noisy iff a uniform draw from (seed, e) is below noisy_fraction.
  double noisy_fraction = 0;
  double noisy_action_noise = 0;
  bool progress = true;
  const std::atomic<bool>* cancel = nullptr;  // set to stop early (the output is then not written)
};

struct CollectSummary {
  int episodes = 0;
  int64_t frames = 0;
  double expert_success_rate = 0;  // in [0, 1]
  double seconds = 0;
  double seconds_per_episode = 0;
  nlohmann::json ToJson() const;
};

// The named collection recipes (issue 12), one definition for the CLI, the pipeline and the workers:
//   v1  the sets before 2026-12-15: pusht noise 0.2, {"friction": 1, "clip_actions": true}, pace 1;
//       cube noise 0.1, episodes end after the first placement;
//   v2  the reference's scale and pace: pusht pace 0.6, detour probability 0.5, per-episode noise in
//       [0.1, 0.4], max 600 steps, the reference's physics; cube 200-step episodes (new targets after each
//       placement), per-episode noise in [0.05, 0.15].
// Sets o->task-specific fields (task must be set); an unknown name is an error listing the valid ones.
Status ApplyCollectRecipe(const std::string& recipe, CollectOptions* o);

// The data sets the shipped models (models/<task>/, see their cards) were trained and are evaluated on: the
// defaults of the sets workers generate (worker/eval_assets.h) and of the hints the CLI prints.
//   pusht  training 8,500 episodes, seed 0, v2; evaluation 200 episodes, seed 1000, v2 (issue 12's models)
//   cube   training 5,000 episodes, seed 0, v2; evaluation 200 episodes, seed 1000, v2 (issue 12's models;
//          the training set is 1 M frames, 1.7 GB, ~75 min to collect with 2 threads, ~35 estimated with --processes 2)
// An unknown task gets the v1 defaults (MakeTask names the error).
struct ShippedSets {
  int train_episodes = 0;
  uint64_t train_seed = 0;
  std::string train_recipe;
  int eval_episodes = 200;
  uint64_t eval_seed = 1000;
  std::string eval_recipe;
  // "prism collect --task T --episodes N --seed S --recipe R --out OUT" for the training or evaluation set
  // (cube: with " --processes 2", see CollectOptions::processes).
  std::string CollectCommand(const std::string& task, bool training, const std::string& out) const;
};
ShippedSets ShippedDataSets(const std::string& task);

int DefaultMaxSteps(const std::string& task);
double DefaultActionNoise(const std::string& task);

// Whether episode e of `seed` uses the larger noise (a pure function of seed, e and the fraction).
bool IsNoisyEpisode(uint64_t seed, int episode, double noisy_fraction);

// Runs one expert episode (exposed for tests and the evaluation-set generator).
Status CollectEpisode(Task& task, Expert& expert, uint64_t seed, int episode, int image_size, int max_steps,
                      Episode* out);

StatusOr<CollectSummary> Collect(const CollectOptions& options);

// The helper side of CollectOptions::processes: collects episodes shard, shard + shards, ... of `options` in
// order on the calling thread and writes each to `fd` as one record (a fixed header, then the episode's
// arrays; same machine and binary at both ends). Stops early, with an error, when options.cancel is set.
Status CollectShard(const CollectOptions& options, int shard, int shards, int fd);

}  // namespace prism
