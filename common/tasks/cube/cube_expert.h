// CubeExpert: a scripted pick-and-place oracle for CubeTask.
//
// Begin() draws the episode's target, a point on the table (cube centre height) with
// x, y uniform in kTargetLow..High, from the seed. Act() runs a small state machine on
// the measured ee and cube poses:
//   approach  above the cube (lifting first if low), gripper open, yaw matched to the
//             cube's nearest face pair
//   descend   to the cube centre height, following the cube
//   close     hold, gripper closed, a fixed number of steps
//   lift      straight up; if the cube did not come along, back to approach
//   carry     above the target (aiming the cube, not the ee, at it)
//   place     down to the table; release: open for a few steps
//   retreat   straight up, gripper open; then done (with ExpertOptions::continue_after_goal:
//             a new target is drawn from (seed, placement count) and the expert starts over)
// Actions steer the task's *commanded* pose (no integral wind-up from tracking lag),
// phase changes use the measured pose. Gaussian noise of std options.action_noise (in
// the normalised [-1, 1] action units) is added to every component, then clipped; the
// noise of step t is drawn from (seed, t), so an episode is a pure function of its seed
// (ExpertOptions::action_noise_max: the episode's std is drawn from the seed).
//
// Act() returns false (and writes a hold action: no motion, gripper open, no noise) once
// the cube is placed and the ee has retreated; callers that want fixed-length episodes
// simply keep stepping with that action.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/tasks/expert.h"
#include "common/util/random.h"

namespace prism {

class CubeTask;

class CubeExpert final : public Expert {
 public:
  static inline const Eigen::Vector2d kTargetLow{0.3, -0.28};
  static inline const Eigen::Vector2d kTargetHigh{0.55, 0.28};

  explicit CubeExpert(const ExpertOptions& options) : options_(options) {}

  void Begin(const Task& task, uint64_t seed) override;
  bool Act(const Task& task, float* action) override;
  // The cube is at the current target; with continue_after_goal, also any earlier placement.
  bool Succeeded(const Task& task) const override;
  // The target cube centre x, y, z (m).
  std::vector<double> GoalVector() const override { return {target_.x(), target_.y(), target_.z()}; }

  enum class Phase { kApproach, kDescend, kClose, kLift, kCarry, kPlace, kRelease, kRetreat, kDone };
  Phase phase() const { return phase_; }
  const Eigen::Vector3d& target() const { return target_; }
  int placements() const { return placements_; }  // targets reached so far this episode

 private:
  void Enter(Phase p);
  // The clean (noise-free) normalised action for this step; may change phase.
  void Plan(const CubeTask& task, float* action);

  ExpertOptions options_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  // Draws target k of the episode (k = 0: the first) from the seed.
  void DrawTarget(int k);

  uint64_t noise_key_ = 0;
  uint64_t seed_ = 0;
  double noise_ = 0;     // this episode's noise std
  int placements_ = 0;
  int step_ = 0;
  Phase phase_ = Phase::kDone;
  int phase_steps_ = 0;  // steps spent in the current phase
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();  // commanded pose when the phase began
  double anchor_yaw_ = 0.0;
  NormalScratch scratch_;
};

}  // namespace prism
