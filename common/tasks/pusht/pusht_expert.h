// PushTExpert: a scripted demonstrator that pushes the T to the fixed goal pose
// (block at (256, 256), angle pi/4), for collecting PushT datasets.
//
// Method: greedy push primitives chosen with the true simulator. A primitive is
// "bring the agent, without touching the block, to just outside a contact point
// on the T's boundary, then push in a fixed direction for k steps". At each
// decision the expert tries every candidate (16 contact points x 3 directions x
// 2 speeds, plus continuing the current push) on a private Clone() of the task:
// it simulates the approach (straight if the path is clear, else via a staging
// point outside the block's bounding circle, orbiting that circle when needed;
// candidates whose approach would disturb the block or take too long are
// dropped), then the push, and keeps the candidate whose best push step gets
// the block closest to the goal (position / 20 px + angle / (pi/9), plus a
// small per-step time cost; reaching the goal beats everything). It then
// executes that approach and push and decides again. Without noise the
// execution replays the simulation exactly; with noise, deciding again after
// every push (or as soon as an approach disturbs the block) absorbs the drift.
//
// Pace (ExpertOptions::pace) scales the push speeds and the approach's top speed, so
// an episode takes about 1/pace as many steps (the reference's episodes are ~2.5x as
// long as ours at pace 1). With ExpertOptions::detour_probability, a seeded share of
// the episodes first pushes the block to a random intermediate pose in [130, 382]^2
// with any angle (reached at twice the success thresholds, or given up after 150
// steps), then to the goal, so the block's poses cover the workspace.
//
// Act() returns false once the block-pose test (pusht::BlockPoseReached) holds (after
// the detour, if any).
// With ExpertOptions::action_noise > 0, Gaussian noise of that std (drawn from
// the Begin() seed and the step index) is added to every action before clipping.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/tasks/expert.h"
#include "common/tasks/pusht/pusht_task.h"
#include "common/util/random.h"

namespace prism {

class PushTExpert final : public Expert {
 public:
  explicit PushTExpert(const ExpertOptions& options) : options_(options) {}

  void Begin(const Task& task, uint64_t seed) override;
  bool Act(const Task& task, float* action) override;
  bool Succeeded(const Task& task) const override { return pusht::BlockPoseReached(task.GetState()); }
  // The fixed goal pose: block x, y, angle.
  std::vector<double> GoalVector() const override { return {pusht::kGoalPose.x, pusht::kGoalPose.y, pusht::kGoalPose.angle}; }

  // How many push primitives this episode has planned so far (for diagnostics).
  int decisions() const { return decisions_; }

 private:
  // A chosen push: where to start (world pixels) and what to do there.
  struct Push {
    double start_x = 0, start_y = 0;   // pre-push agent position
    double normal_x = 0, normal_y = 0;  // outward surface normal at the contact (world)
    double dir_x = 0, dir_y = 0;        // unit push direction (world)
    double speed = 0;                   // action magnitude while pushing
    int steps = 0;                      // push steps to execute
    bool from_here = false;             // continue from the agent's current position (no approach)
  };
  enum class Mode { kPlan, kApproach, kPush };

  // Chooses the next push for state `s`; false if no candidate is valid.
  bool Plan(const TaskState& s);
  // Rolls a push out on sim_ from `start`; returns its best score and writes the step count reaching it.
  double Rollout(const TaskState& start, double dir_x, double dir_y, double speed, int* best_steps);
  // Runs the approach to `target`'s pre-push point on sim_ from `s`: the step
  // count, with the arrival state in *arrival, or -1 if it would disturb the
  // block or take too long. Execution replays the same waypoints.
  int SimulateApproach(const TaskState& s, const Push& target, TaskState* arrival);

  // The next approach waypoint towards target's pre-push point; false once the agent has arrived.
  static bool ApproachWaypoint(const TaskState& s, const Push& target, double* wx, double* wy);

  ExpertOptions options_;
  std::unique_ptr<Task> sim_;  // private rollout copy of the task
  uint64_t noise_key_ = 0;
  double noise_ = 0;                  // this episode's action-noise std
  pusht::BlockPose goal_ = pusht::kGoalPose;  // the pose being pushed to: a detour pose, then the goal
  bool detour_ = false;
  int detour_steps_ = 0;
  uint64_t step_ = 0;
  Mode mode_ = Mode::kPlan;
  Push plan_;
  pusht::BlockPose planned_pose_;  // the block pose the plan was made for
  int mode_steps_ = 0;             // steps spent in the current mode
  int decisions_ = 0;
  NormalScratch scratch_;
};

}  // namespace prism
