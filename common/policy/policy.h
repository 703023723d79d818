// Policy: "given the current observation and the goal, return the next actions".
// BC, every planner method and the oracle are policies; the episode runner only
// knows this interface.
#pragma once

#include <limits>

#include <Eigen/Core>

#include "common/tasks/task.h"
#include "common/util/image.h"
#include "common/util/status.h"

namespace prism {

struct EpisodeGoal {
  TaskState state;  // the goal frame's full simulator state (used only by the oracle)
  Image image;      // the goal observation, rendered at the policy's image size
};

struct ActStats {
  double plan_ms = 0;
  double prior_ms = 0;
};

class Policy {
 public:
  virtual ~Policy() = default;

  // Observation size this policy encodes (0: it needs no images).
  virtual int image_size() const = 0;
  // Starts an episode. `episode_key` carries all randomness of the episode.
  virtual Status Begin(const EpisodeGoal& goal, uint64_t episode_key) = 0;
  // The runner observes every `observe_every()` env steps, from step 0, with the current observation: it calls
  // Observe for each of those that the next Act reads, which is the last `observations_read()` of them before that
  // Act (the others are neither rendered nor passed). An Act that would come at or after the episode's budget is
  // never made, so no observation is passed for it. A policy must keep only what it reads: then skipping an
  // unread observation changes nothing. Default: every observation is read.
  virtual int observe_every() const { return 1; }
  virtual int observations_read() const { return std::numeric_limits<int>::max(); }
  virtual Status Observe(const Image& observation) { (void)observation; return Status::Ok(); }
  // Plans from the task's current state (the oracle reads it; others use their observations) and
  // writes the raw env actions to execute before the next call: actions is A x n, column = one step.
  virtual Status Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) = 0;
};

}  // namespace prism
