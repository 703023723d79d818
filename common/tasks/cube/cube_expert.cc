#include "common/tasks/cube/cube_expert.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/tasks/cube/cube_task.h"

namespace prism {
namespace {

constexpr uint64_t kTargetStream = 0x6375626554617267ull;  // "cubeTarg"
constexpr uint64_t kNoiseStream = 0x637562654E6F6973ull;   // "cubeNois"

constexpr double kHoverHeight = 0.10;   // ee above the cube centre before descending (m)
constexpr double kCarryZ = 0.15;        // ee height while carrying (m)
constexpr double kPlaceClearance = 0.004;  // cube centre this far above rest when released
constexpr double kAlignTol = 0.008;     // xy alignment before descending / placing (m)
constexpr double kYawTol = 0.08;        // rad
constexpr int kCloseSteps = 6;          // 0.3 s: the fingers close in ~0.1 s
constexpr int kReleaseSteps = 5;
constexpr int kPhaseTimeout = 60;       // steps; then start over from approach
constexpr double kCarrySpeed = 0.5;     // largest normalised displacement with the cube
constexpr double kDescendSpeed = 0.6;

double Xy(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).head<2>().norm(); }

// The yaw in [-pi/2, pi/2] nearest `current` that lines the pads up with the cube's faces.
double GraspYaw(double cube_yaw, double current) {
  constexpr double kQuarter = 0.5 * std::numbers::pi;
  double yaw = current + std::remainder(cube_yaw - current, kQuarter);
  if (yaw > kQuarter) yaw -= kQuarter;
  if (yaw < -kQuarter) yaw += kQuarter;
  return yaw;
}

// Normalised action moving the commanded pose to (goal, yaw) with gripper `grip`; the
// position part is scaled so that no component exceeds `speed`.
void Toward(const CubeTask& task, const Eigen::Vector3d& goal, double yaw, double grip, double speed,
            float* action) {
  Eigen::Vector3d d = (goal - task.CommandedPosition()) / CubeTask::kActionScale[0];
  const double largest = d.cwiseAbs().maxCoeff();
  if (largest > speed) d *= speed / largest;
  for (int k = 0; k < 3; ++k) action[k] = static_cast<float>(d[k]);
  action[3] = static_cast<float>(std::clamp((yaw - task.CommandedYaw()) / CubeTask::kActionScale[3], -1.0, 1.0));
  action[4] = static_cast<float>(grip);
}

}  // namespace

void CubeExpert::DrawTarget(int k) {
  float u[2];
  FillUniform(k == 0 ? DeriveKey({kTargetStream, seed_}) : DeriveKey({kTargetStream, seed_, static_cast<uint64_t>(k)}), u, 2);
  target_ = Eigen::Vector3d(kTargetLow.x() + u[0] * (kTargetHigh.x() - kTargetLow.x()),
                            kTargetLow.y() + u[1] * (kTargetHigh.y() - kTargetLow.y()), CubeModel::kHalfCube);
}

void CubeExpert::Begin(const Task& /*task*/, uint64_t seed) {
  seed_ = seed;
  placements_ = 0;
  DrawTarget(0);
  noise_key_ = DeriveKey({kNoiseStream, seed});
  noise_ = options_.EpisodeNoise(seed);
  step_ = 0;
  Enter(Phase::kApproach);
}

void CubeExpert::Enter(Phase p) {
  phase_ = p;
  phase_steps_ = 0;
}

bool CubeExpert::Succeeded(const Task& task) const {
  const auto* cube = dynamic_cast<const CubeTask*>(&task);
  if (cube == nullptr) return false;
  // Continuing episodes end mid-way to a later target: one placement is the expert's success.
  return (options_.continue_after_goal && placements_ > 0) || (cube->CubePosition() - target_).norm() < CubeTask::kSuccessRadius;
}

void CubeExpert::Plan(const CubeTask& task, float* action) {
  const Eigen::Vector3d ee = task.EePosition();
  const Eigen::Vector3d cube = task.CubePosition();
  if (phase_ != Phase::kApproach && phase_ != Phase::kDone && phase_steps_ > kPhaseTimeout) Enter(Phase::kApproach);
  // Holds refer to the commanded pose at phase entry, so noise cannot random-walk them.
  if (phase_steps_ == 0) {
    anchor_ = task.CommandedPosition();
    anchor_yaw_ = task.CommandedYaw();
  }
  ++phase_steps_;
  const Eigen::Vector3d& cmd = anchor_;
  const double hold_yaw = anchor_yaw_;

  switch (phase_) {
    case Phase::kApproach: {
      const double yaw = GraspYaw(task.CubeYaw(), hold_yaw);
      const Eigen::Vector3d hover(cube.x(), cube.y(), cube.z() + kHoverHeight);
      // Low and off to the side: rise first rather than sweep into the cube.
      const bool rise_first = ee.z() < cube.z() + 0.5 * kHoverHeight && Xy(ee, cube) > 2 * kAlignTol;
      const Eigen::Vector3d goal = rise_first ? Eigen::Vector3d(cmd.x(), cmd.y(), hover.z()) : hover;
      Toward(task, goal, yaw, -1.0, 1.0, action);
      if (Xy(ee, cube) < kAlignTol && std::abs(ee.z() - hover.z()) < 0.03 && std::abs(task.EeYaw() - yaw) < kYawTol &&
          task.GripperOpening() > 0.06)
        Enter(Phase::kDescend);
      return;
    }
    case Phase::kDescend: {
      const double yaw = GraspYaw(task.CubeYaw(), hold_yaw);
      Toward(task, cube, yaw, -1.0, kDescendSpeed, action);
      if (Xy(ee, cube) > 3 * kAlignTol) Enter(Phase::kApproach);  // the cube moved away
      else if (ee.z() - cube.z() < 0.006 || phase_steps_ > 25) Enter(Phase::kClose);
      return;
    }
    case Phase::kClose:
      Toward(task, cmd, hold_yaw, 1.0, 1.0, action);
      if (phase_steps_ >= kCloseSteps) Enter(Phase::kLift);
      return;
    case Phase::kLift:
      Toward(task, Eigen::Vector3d(cmd.x(), cmd.y(), kCarryZ), hold_yaw, 1.0, kDescendSpeed, action);
      if (ee.z() > kCarryZ - 0.02) {
        const bool holding = cube.z() > CubeModel::kHalfCube + 0.05 && Xy(cube, ee) < 0.03;
        Enter(holding ? Phase::kCarry : Phase::kApproach);
      }
      return;
    case Phase::kCarry: {
      // Aim the cube, not the ee: keep the measured ee-to-cube offset.
      const Eigen::Vector3d offset = ee - cube;
      const Eigen::Vector3d goal(target_.x() + offset.x(), target_.y() + offset.y(), kCarryZ);
      Toward(task, goal, hold_yaw, 1.0, kCarrySpeed, action);
      if (cube.z() < CubeModel::kHalfCube + 0.03) Enter(Phase::kApproach);  // dropped
      else if (Xy(cube, target_) < kAlignTol) Enter(Phase::kPlace);
      return;
    }
    case Phase::kPlace: {
      const Eigen::Vector3d offset = ee - cube;
      const Eigen::Vector3d goal(target_.x() + offset.x(), target_.y() + offset.y(),
                                 target_.z() + kPlaceClearance + offset.z());
      Toward(task, goal, hold_yaw, 1.0, kDescendSpeed, action);
      if (cube.z() < target_.z() + 1.5 * kPlaceClearance || phase_steps_ > 25) Enter(Phase::kRelease);
      return;
    }
    case Phase::kRelease:
      Toward(task, cmd, hold_yaw, -1.0, 1.0, action);
      if (phase_steps_ >= kReleaseSteps) Enter(Phase::kRetreat);
      return;
    case Phase::kRetreat:
      Toward(task, Eigen::Vector3d(cmd.x(), cmd.y(), target_.z() + kHoverHeight), hold_yaw, -1.0, kDescendSpeed,
             action);
      if (ee.z() > target_.z() + kHoverHeight - 0.02) {
        // Placed well enough? Otherwise pick it up again.
        const bool placed = (cube - target_).norm() < 0.5 * CubeTask::kSuccessRadius;
        if (placed && options_.continue_after_goal) {
          DrawTarget(++placements_);
          Enter(Phase::kApproach);
        } else {
          if (placed) ++placements_;
          Enter(placed ? Phase::kDone : Phase::kApproach);
        }
      }
      return;
    case Phase::kDone:
      Toward(task, cmd, hold_yaw, -1.0, 1.0, action);
      return;
  }
}

bool CubeExpert::Act(const Task& task, float* action) {
  const auto* cube = dynamic_cast<const CubeTask*>(&task);
  if (cube == nullptr) {
    std::fill(action, action + task.action_dim(), 0.0f);
    return false;
  }
  Plan(*cube, action);
  if (phase_ == Phase::kDone) {
    Toward(*cube, cube->CommandedPosition(), cube->CommandedYaw(), -1.0, 1.0, action);
    ++step_;
    return false;
  }
  if (noise_ > 0.0) {
    float noise[CubeTask::kActionDim];
    FillStandardNormal(DeriveKey({noise_key_, static_cast<uint64_t>(step_)}), noise, CubeTask::kActionDim, &scratch_);
    for (int i = 0; i < CubeTask::kActionDim; ++i)
      action[i] = std::clamp(action[i] + static_cast<float>(noise_) * noise[i], -1.0f, 1.0f);
  }
  ++step_;
  return true;
}

}  // namespace prism
