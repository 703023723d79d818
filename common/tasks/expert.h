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

namespace prism {

struct ExpertOptions {
  double action_noise = 0.0;  // std of Gaussian noise added to each (normalised [-1, 1]) action, then clipped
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

StatusOr<std::unique_ptr<Expert>> MakeExpert(std::string_view task_name, const ExpertOptions& options);

}  // namespace prism
