#include "common/tasks/cube/ik.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace prism {
namespace {

constexpr int kN = CubeModel::kArmJoints;
constexpr int kMaxNv = 32;                  // checked against the model at load (cube_model.cc)
constexpr double kLambdaSq = 1e-4;          // DLS damping: bounded steps near the straight arm
constexpr double kOrientationWeight = 0.3;  // m per rad: rotation errors count a little less
constexpr double kMaxStep = 0.4;            // rad, largest joint change per iteration
constexpr double kPositionTol = 1e-5;       // m
constexpr double kOrientationTol = 1e-4;    // rad

void TargetQuat(const CubeModel& cm, double yaw, double out[4]) {
  const double yaw_quat[4] = {std::cos(0.5 * yaw), 0.0, 0.0, std::sin(0.5 * yaw)};
  mju_mulQuat(out, yaw_quat, cm.down_quat.data());
}

void SetArm(const CubeModel& cm, mjData* d, const ArmJoints& q) {
  for (int i = 0; i < kN; ++i) d->qpos[cm.arm_qpos[i]] = q[i];
}

}  // namespace

double YawOfSiteMatrix(const CubeModel& cm, const double* xmat) {
  double down[9];
  mju_quat2Mat(down, cm.down_quat.data());
  // M = R * R_down^T; for a pure yaw, M = Rz(yaw).
  double m00 = 0.0, m10 = 0.0;
  for (int k = 0; k < 3; ++k) {
    m00 += xmat[0 * 3 + k] * down[0 * 3 + k];
    m10 += xmat[1 * 3 + k] * down[0 * 3 + k];
  }
  return std::atan2(m10, m00);
}

void ArmForwardKinematics(const CubeModel& cm, mjData* scratch, const ArmJoints& q, Eigen::Vector3d* position,
                          double* yaw) {
  const mjModel* m = cm.model.get();
  SetArm(cm, scratch, q);
  mj_kinematics(m, scratch);
  const double* p = scratch->site_xpos + 3 * cm.ee_site;
  *position = Eigen::Vector3d(p[0], p[1], p[2]);
  *yaw = YawOfSiteMatrix(cm, scratch->site_xmat + 9 * cm.ee_site);
}

IkResult SolveArmIk(const CubeModel& cm, mjData* scratch, const Eigen::Vector3d& position, double yaw,
                    ArmJoints* q, int max_iterations) {
  const mjModel* m = cm.model.get();
  double target_quat[4];
  TargetQuat(cm, yaw, target_quat);
  double jacp[3 * kMaxNv], jacr[3 * kMaxNv];
  const Eigen::Matrix<double, 6, 1> weight =
      (Eigen::Matrix<double, 6, 1>() << 1, 1, 1, kOrientationWeight, kOrientationWeight, kOrientationWeight)
          .finished();

  IkResult result;
  for (int iter = 0;; ++iter) {
    SetArm(cm, scratch, *q);
    mj_kinematics(m, scratch);
    mj_comPos(m, scratch);

    // Errors: position in world coordinates; orientation as the world-frame rotation
    // vector taking the current site frame to the target frame.
    const double* p = scratch->site_xpos + 3 * cm.ee_site;
    Eigen::Matrix<double, 6, 1> e;
    for (int k = 0; k < 3; ++k) e[k] = position[k] - p[k];
    double site_quat[4], inv[4], err_quat[4], rotvec[3];
    mju_mat2Quat(site_quat, scratch->site_xmat + 9 * cm.ee_site);
    mju_negQuat(inv, site_quat);
    mju_mulQuat(err_quat, target_quat, inv);
    if (err_quat[0] < 0) for (double& v : err_quat) v = -v;  // the short way round
    mju_quat2Vel(rotvec, err_quat, 1.0);
    for (int k = 0; k < 3; ++k) e[3 + k] = rotvec[k];

    result.iterations = iter;
    result.position_error = e.head<3>().norm();
    result.orientation_error = e.tail<3>().norm();
    result.converged = result.position_error < kPositionTol && result.orientation_error < kOrientationTol;
    if (result.converged || iter >= max_iterations) break;

    mj_jacSite(m, scratch, jacp, jacr, cm.ee_site);
    Eigen::Matrix<double, 6, kN> J;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < kN; ++c) {
        J(r, c) = jacp[r * m->nv + cm.arm_dof[c]];
        J(3 + r, c) = jacr[r * m->nv + cm.arm_dof[c]];
      }
    const Eigen::Matrix<double, kN, 6> JtW = J.transpose() * weight.asDiagonal();
    Eigen::Matrix<double, kN, kN> H = JtW * J;
    H.diagonal().array() += kLambdaSq;
    Eigen::Matrix<double, kN, 1> dq = H.ldlt().solve(JtW * e);
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > kMaxStep) dq *= kMaxStep / largest;
    for (int i = 0; i < kN; ++i) (*q)[i] = std::clamp((*q)[i] + dq[i], cm.arm_low[i], cm.arm_high[i]);
  }
  return result;
}

}  // namespace prism
