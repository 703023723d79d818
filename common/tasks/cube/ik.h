// Damped-least-squares inverse kinematics for the Cube arm.
//
// The task is the full pose of the "ee" site: a position and a top-down orientation
// with a given yaw (the tool's z axis along world -z, rotated by yaw about world z).
// Position (3) and orientation (3) errors are driven to zero with
//   dq = (J^T W J + lambda^2 I)^-1 J^T W e,   J = [jacp; jacr] from mj_jacSite,
// over the five arm joints, each iterate clamped to the joint ranges. The arm's three
// parallel pitch axes cannot tilt the tool sideways, so that orientation row is zero
// for every configuration: five joints, five reachable constraints, no null space.
#pragma once

#include <array>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "common/tasks/cube/cube_model.h"

namespace prism {

struct IkResult {
  int iterations = 0;
  double position_error = 0.0;     // m, at the returned joints
  double orientation_error = 0.0;  // rad
  bool converged = false;          // both under the solver's tolerances
};

using ArmJoints = std::array<double, CubeModel::kArmJoints>;

// Solves for arm joints putting the ee site at `position` with tool yaw `yaw`.
// `q` holds the initial guess (e.g. the previous joint targets) and receives the
// solution. `scratch` is an mjData of the same model used only for kinematics: its
// arm joint positions are overwritten, nothing else in it matters. Deterministic.
IkResult SolveArmIk(const CubeModel& cm, mjData* scratch, const Eigen::Vector3d& position, double yaw,
                    ArmJoints* q, int max_iterations = 30);

// The ee site's position and yaw for arm joints `q` (forward kinematics on `scratch`).
void ArmForwardKinematics(const CubeModel& cm, mjData* scratch, const ArmJoints& q, Eigen::Vector3d* position,
                          double* yaw);

// Yaw of a site orientation (row-major 3x3, as mjData::site_xmat) relative to the
// model's top-down orientation: the rotation angle about world z that best maps
// the down pose onto it.
double YawOfSiteMatrix(const CubeModel& cm, const double* xmat);

}  // namespace prism
