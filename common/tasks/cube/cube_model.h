// CubeModel: the compiled Cube scene (cube_scene.xml, embedded in the binary at build
// time) and the indices and constants the task, its IK and its expert share.
//
// The mjModel is loaded once per process and shared read-only by every CubeTask
// (MuJoCo never writes to a model while simulating or rendering).
#pragma once

#include <array>
#include <memory>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "common/util/status.h"

namespace prism {

struct CubeModel {
  static constexpr int kArmJoints = 5;  // base yaw, shoulder, elbow, wrist pitch, tool roll

  std::shared_ptr<const mjModel> model;

  // Arm joints in chain order: qpos / dof addresses, actuator ids, joint ranges.
  std::array<int, kArmJoints> arm_qpos{}, arm_dof{}, arm_actuator{};
  std::array<double, kArmJoints> arm_low{}, arm_high{};
  // Gripper fingers (left, right): each slides 0 (closed) .. kFingerTravel (open).
  std::array<int, 2> finger_qpos{}, finger_dof{}, finger_actuator{};
  static constexpr double kFingerTravel = 0.04;  // m per finger

  int cube_qpos = -1;  // free joint: x, y, z, qw, qx, qy, qz
  int cube_dof = -1;
  int ee_site = -1;    // between the finger pads
  int camera = -1;     // the fixed third-person camera "front"

  // Orientation of the ee site when the tool points straight down with yaw 0
  // (MuJoCo quaternion w, x, y, z). EE yaw is measured against it about world z.
  std::array<double, 4> down_quat{};
  // The home pose: ee here (robot frame, m), yaw 0, gripper open.
  static inline const Eigen::Vector3d kHomePosition{0.4, 0.0, 0.2};
  // Arm joint angles of the home pose, solved by IK at load.
  std::array<double, kArmJoints> home_qpos{};

  static constexpr double kHalfCube = 0.02;  // cube half-size (m)
  static constexpr int kMaxRenderSize = 512; // the scene's offscreen buffer (visual/global)
};

// The shared model, loaded on first use. Fails (InvalidArgument / Internal) only if the
// embedded scene does not compile or lacks a named element the code relies on.
// The first call also installs an mju_user_error handler that throws (unless the
// program set one): MuJoCo's default exits the process, and the renderer turns the
// exception from a failed mjr_makeContext into a Status.
StatusOr<std::shared_ptr<const CubeModel>> LoadCubeModel();

// The embedded MJCF text (generated from cube_scene.xml by CMake).
extern const char kCubeSceneXml[];

}  // namespace prism
