// Expert: a scripted demonstrator for one task, used to collect datasets.
//
// Begin() starts an episode from the task's current state and may draw the
// episode's own goal from the seed (Cube: a random target position; PushT: the
// fixed goal pose). Act() returns the next raw env action. All randomness
// (targets, action noise) flows from the seed given to Begin().
#pragma once

#include <memory>
#include <string_view>

#include "common/tasks/task.h"
#include "common/util/random.h"

namespace prism {

struct ExpertOptions {
  double action_noise = 0.0;  // std of Gaussian noise added to each (normalised [-1, 1]) action, then clipped
  // > action_noise: each episode draws its own noise std uniformly from [action_noise, action_noise_max]
  // (from the Begin() seed), so one set holds episodes of many noise levels, as the reference's.
  double action_noise_max = 0.0;
  // Speed factor in (0, 1]: the expert's action magnitudes are scaled by it (PushT: push speeds and the
  // approach's saturation), so episodes take about 1/pace as many steps. 1 = the original expert.
  double pace = 1.0;
  // PushT: the share of episodes (drawn from the seed) that first push the block to a random
  // intermediate pose anywhere in the workspace, then to the goal, so block poses cover the workspace.
  double detour_probability = 0.0;
  // Cube: after a placement, draw a new target (seeded) and carry on instead of stopping, so
  // an episode runs its whole step limit (the reference's episodes are 200 steps long).
  bool continue_after_goal = false;
  // The episode's noise std: action_noise, or a seeded uniform draw in [action_noise, action_noise_max].
  double EpisodeNoise(uint64_t seed) const;
};

class Expert {
 public:
  virtual ~Expert() = default;
  virtual void Begin(const Task& task, uint64_t seed) = 0;
  // Writes task.action_dim() values. Returns false once the expert is done (goal reached and settled).
  virtual bool Act(const Task& task, float* action) = 0;
  // Whether the task's current state meets this episode's expert goal.
  virtual bool Succeeded(const Task& task) const = 0;
  // A goal description for dataset attributes and debugging (e.g. the cube target).
  virtual std::vector<double> GoalVector() const = 0;
};

inline double ExpertOptions::EpisodeNoise(uint64_t seed) const {
  if (action_noise_max <= action_noise) return action_noise;
  const double u = static_cast<double>(DeriveKey({seed, 0x4E6F697365ull}) >> 11) * 0x1.0p-53;  // "Noise"
  return action_noise + u * (action_noise_max - action_noise);
}

StatusOr<std::unique_ptr<Expert>> MakeExpert(std::string_view task_name, const ExpertOptions& options);

}  // namespace prism
