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

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/tasks/expert.h"
#include "common/util/status.h"

namespace prism {

struct CollectOptions {
  std::string task;
  int episodes = 100;
  uint64_t seed = 0;
  std::string out;
  int image_size = 64;
  int workers = 1;
  int max_steps = 0;          // 0: the task's default (pusht 300, cube 200)
  double action_noise = -1;   // < 0: the task's default (pusht 0.2, cube 0.1: diverse data for the world model)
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

int DefaultMaxSteps(const std::string& task);
double DefaultActionNoise(const std::string& task);

// Whether episode e of `seed` uses the larger noise (a pure function of seed, e and the fraction).
bool IsNoisyEpisode(uint64_t seed, int episode, double noisy_fraction);

// Runs one expert episode (exposed for tests and the evaluation-set generator).
Status CollectEpisode(Task& task, Expert& expert, uint64_t seed, int episode, int image_size, int max_steps,
                      Episode* out);

StatusOr<CollectSummary> Collect(const CollectOptions& options);

}  // namespace prism
