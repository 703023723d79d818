// PushT: push a T-shaped block to a fixed goal pose with a disc agent, on Box2D.
//
// Semantics follow the reference gym-pusht environment (protocol.md section 5):
// a 512 x 512 pixel world with walls at 5 and 506, a disc agent of radius 15
// driven by a PD rule towards a relative target (agent position + 100 * action)
// for 10 substeps of 10 ms per env step, and a T block of mass 1 that only moves
// while something pushes it (the reference engine's damping 0).
//
// Conventions (the reference's, kept everywhere: state, success, rendering):
//   * Pixel units; x to the right, y DOWN (the screen's direction). Row r of a
//     rendered image shows world y = (r + 0.5) * 512 / size.
//   * An angle rotates body coordinates into world coordinates with the usual
//     matrix [cos -sin; sin cos]; with y down, a positive angle turns clockwise
//     on screen.
//   * The block's pose (x, y, angle) is that of its body origin: the midpoint of
//     the top edge of the T's bar. In body coordinates the bar spans
//     x in [-60, 60], y in [0, 30] and the stem x in [-15, 15], y in [30, 120];
//     the centre of gravity is the mean of the two rectangles' centroids,
//     (0, 45) (not the area-weighted centroid), as gym-pusht sets it.
//   * The block angle in the state is wrapped to [-pi, pi) after every step.
//
// Physics mapping: Box2D works in metres at kPixelsPerMetre; the state and the
// API stay in pixels. The state vector (7 doubles) is the *whole* simulator
// state: every Step() builds a fresh Box2D world from it, so no hidden solver
// state (warm-starting impulses, contact lists, broad-phase trees) survives
// between env steps and SetState(GetState()) reproduces trajectories bit for bit.
#pragma once

#include <array>
#include <memory>
#include <numbers>
#include <string_view>
#include <vector>

#include "common/tasks/pusht/pusht_geometry.h"
#include "common/tasks/task.h"

namespace prism {


// Simulator options (MakeTask("pusht", {"friction": .., "clip_actions": ..})).
struct PushTOptions {
  double friction = pusht::kFriction;  // agent and block fixtures
  // false (the reference): target = position + 100 * action with the action as given,
  // so |a| > 1 moves the agent further; true: clip each component to [-1, 1] first
  // (what the -v1 datasets were collected with).
  bool clip_actions = false;
  // Parses {"friction": number >= 0, "clip_actions": bool}; missing fields keep their
  // defaults; an unknown field or a wrong type is an error naming it.
  static StatusOr<PushTOptions> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const { return {{"friction", friction}, {"clip_actions", clip_actions}}; }
};

class PushTTask final : public Task {
 public:
  explicit PushTTask(const PushTOptions& options = {});

  std::string_view name() const override { return "pusht"; }
  nlohmann::json options() const override { return options_.ToJson(); }
  int action_dim() const override { return 2; }
  Eigen::VectorXf action_low() const override { return Eigen::VectorXf::Constant(2, -1.0f); }
  Eigen::VectorXf action_high() const override { return Eigen::VectorXf::Constant(2, 1.0f); }

  // Agent x, y uniform in [50, 450], block x, y in [100, 400], angle in [-pi, pi),
  // agent at rest; redrawn (deterministically) while the agent overlaps the block
  // or the T overlaps a wall.
  void Reset(uint64_t seed) override;
  TaskState GetState() const override { return TaskState(state_.begin(), state_.end()); }
  // Needs kStateSize finite values; the angle is taken as given (not wrapped).
  Status SetState(const TaskState& state) override;
  // Non-finite action components count as 0; the rest are used as given, or
  // clipped to [-1, 1] with PushTOptions::clip_actions.
  void Step(const float* action) override;
  void SettleAfterSetState() override;
  std::string render_style() const override {
    return "prism-flat-v1: walls, T block (LightSlateGray) and agent disc (RoyalBlue) as flat anti-aliased fills drawn "
           "directly at the output size, no goal T, no outlines";
  }
  Status Render(int size, Image* out) override;
  bool IsSuccess(const TaskState& goal) const override;
  double Distance(const TaskState& goal) const override;
  std::vector<float> ObservationState() const override;
  std::vector<int> ObjectPositionColumns() const override { return {pusht::kBlockX, pusht::kBlockY}; }
  std::vector<int> AgentPositionColumns() const override { return {pusht::kAgentX, pusht::kAgentY}; }
  std::vector<std::string> ObservationStateNames() const override {
    return {"agent_x", "agent_y", "block_x", "block_y", "block_angle", "agent_vx", "agent_vy"};
  }
  std::vector<int> ObservationAngleColumns() const override { return {pusht::kBlockAngle}; }
  std::unique_ptr<Task> Clone() const override;

  // Render() plus the goal pose's T outline in green (debugging and docs only;
  // never an observation).
  Status RenderDebug(int size, Image* out, const pusht::BlockPose& goal = pusht::kGoalPose) const;

  pusht::BlockPose block_pose() const { return {state_[pusht::kBlockX], state_[pusht::kBlockY], state_[pusht::kBlockAngle]}; }

 private:
  // Moves the block along the agent's path px/py/vx/vy[0..substeps] (Box2D, one substep per
  // entry), skipping the physics when the path never comes within reach of the block.
  void MoveBlock(const double* px, const double* py, const double* vx, const double* vy, int substeps,
                 double max_move);
  // Draws the scene (and optionally a goal outline) at size x size.
  Status Draw(int size, const pusht::BlockPose* goal, Image* out) const;

  PushTOptions options_;
  std::array<double, pusht::kStateSize> state_{};
  // Storage for the per-step Box2D world (rebuilt from state_ at every Step;
  // never state). Kept to reuse its ~100 KB between steps.
  struct Physics;
  struct PhysicsDeleter {
    void operator()(Physics* p) const;
  };
  std::unique_ptr<Physics, PhysicsDeleter> physics_;
};

}  // namespace prism
