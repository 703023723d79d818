// CubeTask: a 5-joint arm with a parallel gripper and one 4 cm cube on a table, in
// MuJoCo 2.2 (modelled on OGBench cube-single; the scene is cube_scene.xml).
//
// Frames and units: metres and radians in the robot frame, which is the world frame:
// the arm base is at the origin on the table top (z = 0), +x points over the table.
//
// Action (5 values, each clipped to [-1, 1]; non-finite values count as 0), scaled by
// [0.05, 0.05, 0.05, 0.3, 1.0]:
//   0..2  displacement of the commanded end-effector position (m),
//   3     change of the commanded end-effector yaw (rad),
//   4     gripper command, absolute: -1 fully open (8.2 cm between the pads), +1 closed.
// The commanded position is kept inside the workspace box kWorkspaceLow..High and the
// commanded yaw inside [-pi/2, pi/2] (the cube is symmetric under quarter turns).
// Each Step: damped-least-squares IK (ik.h) turns the commanded pose (tool pointing
// down) into joint targets for the position actuators, seeded from the previous
// targets; then 25 physics steps of 0.002 s (20 Hz control). Gravity and Coriolis
// forces on the arm and fingers are cancelled each physics step.
//
// State (GetState / SetState), StateSize() doubles:
//   [0]                time
//   qpos (nq = 14)     arm joints (5), fingers (2), cube x y z qw qx qy qz
//   qvel (nv = 13), act (na = 0), ctrl (nu = 7),
//   qacc_warmstart (nv) MuJoCo's solver warm start: needed for bit-exact replay,
//   controller (5)     commanded ee x, y, z, yaw, gripper command.
// Nothing else carries over between steps, so SetState(GetState()) and the same
// actions reproduce a trajectory bit for bit, on this instance or any other.
//
// ObservationState() (12 floats): ee position (3), ee yaw (1), gripper opening (1, the
// two fingers' travel summed, 0 closed .. 0.08 m open; the pad gap is 2 mm more), cube
// position (3), cube orientation quaternion w, x, y, z (4). All measured, not commanded.
// StateSize() is 53.
//
// IsSuccess(goal): the cube centre within kSuccessRadius (0.04 m) of the goal state's
// cube centre. Distance(goal): that cube-centre distance in metres (no other terms).
// A goal vector of the wrong size is never a success and is infinitely far.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string_view>
#include <vector>

#include <mujoco/mujoco.h>

#include "common/tasks/cube/cube_model.h"
#include "common/tasks/cube/cube_renderer.h"
#include "common/tasks/cube/ik.h"
#include "common/tasks/task.h"

namespace prism {

class CubeTask final : public Task {
 public:
  static constexpr int kActionDim = 5;
  static constexpr double kActionScale[kActionDim] = {0.05, 0.05, 0.05, 0.3, 1.0};
  static constexpr int kSubsteps = 25;
  static inline const Eigen::Vector3d kWorkspaceLow{0.25, -0.35, 0.02};
  static inline const Eigen::Vector3d kWorkspaceHigh{0.6, 0.35, 0.35};
  static constexpr double kMaxYaw = 1.5707963267948966;  // pi / 2
  // Reset: the arm at home (ee here, yaw 0, gripper open); the cube flat on the table at
  // a uniform position in kCubeSpawnLow..High (x, y) with a uniform yaw in [-pi, pi).
  static inline const Eigen::Vector3d kHomePosition = CubeModel::kHomePosition;
  static inline const Eigen::Vector2d kCubeSpawnLow{0.3, -0.28};
  static inline const Eigen::Vector2d kCubeSpawnHigh{0.55, 0.28};
  static constexpr double kSuccessRadius = 0.04;
  static constexpr int kObservationDim = 12;

  static StatusOr<std::unique_ptr<CubeTask>> Create();
  ~CubeTask() override;

  // Task.
  std::string_view name() const override { return "cube"; }
  int action_dim() const override { return kActionDim; }
  Eigen::VectorXf action_low() const override { return Eigen::VectorXf::Constant(kActionDim, -1.0f); }
  Eigen::VectorXf action_high() const override { return Eigen::VectorXf::Constant(kActionDim, 1.0f); }
  void Reset(uint64_t seed) override;
  TaskState GetState() const override;
  Status SetState(const TaskState& state) override;
  void Step(const float* action) override;
  // size in [1, 512]. Unavailable (with the GL error) where no GL context can be made.
  Status Render(int size, Image* out) override;
  std::string render_style() const override {
    return "prism-mujoco-v1: MuJoCo's OpenGL renderer of cube_scene.xml from its \"front\" camera, at the output size";
  }
  bool IsSuccess(const TaskState& goal) const override;
  double Distance(const TaskState& goal) const override;
  std::vector<float> ObservationState() const override;
  std::vector<int> ObjectPositionColumns() const override { return {5, 6, 7}; }  // cube x, y, z
  std::vector<int> AgentPositionColumns() const override { return {0, 1, 2}; }  // ee x, y, z
  std::vector<std::string> ObservationStateNames() const override {
    return {"ee_x", "ee_y", "ee_z", "ee_yaw", "gripper", "cube_x", "cube_y", "cube_z", "cube_qw", "cube_qx", "cube_qy",
            "cube_qz"};
  }
  std::vector<int> ObservationAngleColumns() const override { return {3}; }  // ee_yaw
  std::unique_ptr<Task> Clone() const override;

  int StateSize() const;

  // Measured quantities (as in ObservationState, in double precision).
  Eigen::Vector3d EePosition() const;
  double EeYaw() const;
  double GripperOpening() const;
  Eigen::Vector3d CubePosition() const;
  Eigen::Vector4d CubeQuaternion() const;  // w, x, y, z
  // The cube's yaw about world z (meaningful while it rests on a face).
  double CubeYaw() const;

  // The controller's internal state.
  const Eigen::Vector3d& CommandedPosition() const { return target_pos_; }
  double CommandedYaw() const { return target_yaw_; }
  double GripperCommand() const { return gripper_cmd_; }

  // Places the cube at rest at `position` with yaw `yaw` (for tests and goal states).
  void SetCubePose(const Eigen::Vector3d& position, double yaw);
  // The current state with the cube moved to `position` (yaw kept): a goal for IsSuccess.
  TaskState GoalStateWithCubeAt(const Eigen::Vector3d& position) const;

  const CubeModel& model() const { return *cm_; }

 private:
  explicit CubeTask(std::shared_ptr<const CubeModel> cm);
  void RefreshKinematics();
  Eigen::Vector3d CubePositionIn(const TaskState& state) const;

  std::shared_ptr<const CubeModel> cm_;
  mjData* data_ = nullptr;     // the simulation
  mjData* scratch_ = nullptr;  // IK's kinematics only; never part of the state
  std::vector<mjtNum> qpos_backup_;
  Eigen::Vector3d target_pos_;
  double target_yaw_ = 0.0;
  double gripper_cmd_ = -1.0;
  std::unique_ptr<CubeRenderer> renderer_;  // made on first Render()
  Status renderer_status_;                  // why it could not be made, if so
};

}  // namespace prism
