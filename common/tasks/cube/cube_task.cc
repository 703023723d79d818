#include "common/tasks/cube/cube_task.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>

#include "common/tasks/cube/cube_expert.h"
#include "common/tasks/task_factories.h"
#include "common/util/random.h"

namespace prism {
namespace {

constexpr uint64_t kResetStream = 0x6375626552657365ull;  // "cubeRese": Reset's draws
constexpr int kControllerSize = 5;                        // target x, y, z, yaw, gripper

double Clip(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

// Joint target of each finger for a gripper command in [-1 (open), +1 (closed)].
double FingerTarget(double command) { return 0.5 * CubeModel::kFingerTravel * (1.0 - command); }

}  // namespace

StatusOr<std::unique_ptr<CubeTask>> CubeTask::Create() {
  PRISM_ASSIGN_OR_RETURN(std::shared_ptr<const CubeModel> cm, LoadCubeModel());
  std::unique_ptr<CubeTask> task(new CubeTask(std::move(cm)));
  task->Reset(0);
  return task;
}

CubeTask::CubeTask(std::shared_ptr<const CubeModel> cm)
    : cm_(std::move(cm)),
      data_(mj_makeData(cm_->model.get())),
      scratch_(mj_makeData(cm_->model.get())),
      qpos_backup_(static_cast<size_t>(cm_->model->nq)),
      target_pos_(kHomePosition) {}

CubeTask::~CubeTask() {
  renderer_.reset();
  mj_deleteData(scratch_);
  mj_deleteData(data_);
}

int CubeTask::StateSize() const {
  const mjModel* m = cm_->model.get();
  return 1 + m->nq + m->nv + m->na + m->nu + m->nv + kControllerSize;
}

void CubeTask::RefreshKinematics() {
  // Positions-stage quantities (site and body poses) of the current qpos, for the
  // observation. The next mj_step recomputes all of them, so this never feeds back,
  // except that mj_kinematics normalises quaternions in qpos in place: renormalising
  // can flip last bits, so qpos is restored and the state stays exactly as it was.
  const mjModel* m = cm_->model.get();
  std::memcpy(qpos_backup_.data(), data_->qpos, sizeof(mjtNum) * m->nq);
  mj_kinematics(m, data_);
  std::memcpy(data_->qpos, qpos_backup_.data(), sizeof(mjtNum) * m->nq);
}

void CubeTask::Reset(uint64_t seed) {
  const mjModel* m = cm_->model.get();
  mj_resetData(m, data_);
  for (int i = 0; i < CubeModel::kArmJoints; ++i) {
    data_->qpos[cm_->arm_qpos[i]] = cm_->home_qpos[i];
    data_->ctrl[cm_->arm_actuator[i]] = cm_->home_qpos[i];
  }
  for (int i = 0; i < 2; ++i) {
    data_->qpos[cm_->finger_qpos[i]] = CubeModel::kFingerTravel;
    data_->ctrl[cm_->finger_actuator[i]] = CubeModel::kFingerTravel;
  }
  float u[3];
  FillUniform(DeriveKey({kResetStream, seed}), u, 3);
  const Eigen::Vector3d cube(kCubeSpawnLow.x() + u[0] * (kCubeSpawnHigh.x() - kCubeSpawnLow.x()),
                             kCubeSpawnLow.y() + u[1] * (kCubeSpawnHigh.y() - kCubeSpawnLow.y()),
                             CubeModel::kHalfCube);
  target_pos_ = kHomePosition;
  target_yaw_ = 0.0;
  gripper_cmd_ = -1.0;
  SetCubePose(cube, std::numbers::pi * (2.0 * u[2] - 1.0));
}

TaskState CubeTask::GetState() const {
  const mjModel* m = cm_->model.get();
  TaskState s;
  s.reserve(StateSize());
  s.push_back(data_->time);
  s.insert(s.end(), data_->qpos, data_->qpos + m->nq);
  s.insert(s.end(), data_->qvel, data_->qvel + m->nv);
  s.insert(s.end(), data_->act, data_->act + m->na);
  s.insert(s.end(), data_->ctrl, data_->ctrl + m->nu);
  s.insert(s.end(), data_->qacc_warmstart, data_->qacc_warmstart + m->nv);
  s.insert(s.end(), {target_pos_.x(), target_pos_.y(), target_pos_.z(), target_yaw_, gripper_cmd_});
  return s;
}

Status CubeTask::SetState(const TaskState& state) {
  const mjModel* m = cm_->model.get();
  if (static_cast<int>(state.size()) != StateSize())
    return InvalidArgument("cube state: expected " + std::to_string(StateSize()) + " values, got " +
                           std::to_string(state.size()));
  for (size_t i = 0; i < state.size(); ++i)
    if (!std::isfinite(state[i])) return InvalidArgument("cube state: value " + std::to_string(i) + " is not finite");
  const double* q = state.data() + 1 + cm_->cube_qpos + 3;
  if (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] < 1e-12)
    return InvalidArgument("cube state: the cube quaternion is zero");

  const double* p = state.data();
  data_->time = *p++;
  auto take = [&p](mjtNum* dst, int n) {
    std::memcpy(dst, p, sizeof(mjtNum) * n);
    p += n;
  };
  take(data_->qpos, m->nq);
  take(data_->qvel, m->nv);
  take(data_->act, m->na);
  take(data_->ctrl, m->nu);
  take(data_->qacc_warmstart, m->nv);
  target_pos_ = Eigen::Vector3d(p[0], p[1], p[2]);
  target_yaw_ = p[3];
  gripper_cmd_ = p[4];
  RefreshKinematics();
  return Status::Ok();
}

void CubeTask::Step(const float* action) {
  const mjModel* m = cm_->model.get();
  double a[kActionDim];
  for (int i = 0; i < kActionDim; ++i) {
    const double v = std::isfinite(action[i]) ? static_cast<double>(action[i]) : 0.0;
    a[i] = Clip(v, -1.0, 1.0) * kActionScale[i];
  }
  for (int k = 0; k < 3; ++k)
    target_pos_[k] = Clip(target_pos_[k] + a[k], kWorkspaceLow[k], kWorkspaceHigh[k]);
  target_yaw_ = Clip(target_yaw_ + a[3], -kMaxYaw, kMaxYaw);
  gripper_cmd_ = a[4];

  // Joint targets: IK from the previous targets (part of the state, so replay is exact).
  ArmJoints q;
  for (int i = 0; i < CubeModel::kArmJoints; ++i) q[i] = data_->ctrl[cm_->arm_actuator[i]];
  SolveArmIk(*cm_, scratch_, target_pos_, target_yaw_, &q);
  for (int i = 0; i < CubeModel::kArmJoints; ++i) data_->ctrl[cm_->arm_actuator[i]] = q[i];
  for (int i = 0; i < 2; ++i) data_->ctrl[cm_->finger_actuator[i]] = FingerTarget(gripper_cmd_);

  for (int s = 0; s < kSubsteps; ++s) {
    mj_step1(m, data_);
    // Gravity and Coriolis compensation: qfrc_bias was just computed for this step.
    for (int i = 0; i < CubeModel::kArmJoints; ++i)
      data_->qfrc_applied[cm_->arm_dof[i]] = data_->qfrc_bias[cm_->arm_dof[i]];
    for (int i = 0; i < 2; ++i) data_->qfrc_applied[cm_->finger_dof[i]] = data_->qfrc_bias[cm_->finger_dof[i]];
    mj_step2(m, data_);
  }
  RefreshKinematics();
}

Status CubeTask::Render(int size, Image* out) {
  if (!renderer_) {
    if (!renderer_status_.ok()) return renderer_status_;
    auto r = CubeRenderer::Create(cm_);
    if (!r.ok()) {
      renderer_status_ = r.status().WithContext("cube render");
      return renderer_status_;
    }
    renderer_ = std::move(r).value();
  }
  return renderer_->Render(data_->qpos, size, out);
}

Eigen::Vector3d CubeTask::CubePositionIn(const TaskState& state) const {
  const double* p = state.data() + 1 + cm_->cube_qpos;
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

bool CubeTask::IsSuccess(const TaskState& goal) const { return Distance(goal) < kSuccessRadius; }

double CubeTask::Distance(const TaskState& goal) const {
  if (static_cast<int>(goal.size()) != StateSize()) return std::numeric_limits<double>::infinity();
  return (CubePosition() - CubePositionIn(goal)).norm();
}

Eigen::Vector3d CubeTask::EePosition() const {
  const double* p = data_->site_xpos + 3 * cm_->ee_site;
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

double CubeTask::EeYaw() const { return YawOfSiteMatrix(*cm_, data_->site_xmat + 9 * cm_->ee_site); }

double CubeTask::GripperOpening() const {
  return data_->qpos[cm_->finger_qpos[0]] + data_->qpos[cm_->finger_qpos[1]];
}

Eigen::Vector3d CubeTask::CubePosition() const {
  const double* p = data_->qpos + cm_->cube_qpos;
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Vector4d CubeTask::CubeQuaternion() const {
  const double* q = data_->qpos + cm_->cube_qpos + 3;
  return Eigen::Vector4d(q[0], q[1], q[2], q[3]);
}

double CubeTask::CubeYaw() const {
  double quat[4], mat[9];
  mju_copy4(quat, data_->qpos + cm_->cube_qpos + 3);
  mju_normalize4(quat);
  mju_quat2Mat(mat, quat);
  return std::atan2(mat[3], mat[0]);
}

std::vector<float> CubeTask::ObservationState() const {
  const Eigen::Vector3d ee = EePosition(), cube = CubePosition();
  const Eigen::Vector4d q = CubeQuaternion();
  return {static_cast<float>(ee.x()),   static_cast<float>(ee.y()),   static_cast<float>(ee.z()),
          static_cast<float>(EeYaw()),  static_cast<float>(GripperOpening()),
          static_cast<float>(cube.x()), static_cast<float>(cube.y()), static_cast<float>(cube.z()),
          static_cast<float>(q[0]),     static_cast<float>(q[1]),     static_cast<float>(q[2]),
          static_cast<float>(q[3])};
}

void CubeTask::SetCubePose(const Eigen::Vector3d& position, double yaw) {
  double* q = data_->qpos + cm_->cube_qpos;
  q[0] = position.x();
  q[1] = position.y();
  q[2] = position.z();
  q[3] = std::cos(0.5 * yaw);
  q[4] = 0.0;
  q[5] = 0.0;
  q[6] = std::sin(0.5 * yaw);
  for (int k = 0; k < 6; ++k) data_->qvel[cm_->cube_dof + k] = 0.0;
  RefreshKinematics();
}

TaskState CubeTask::GoalStateWithCubeAt(const Eigen::Vector3d& position) const {
  TaskState s = GetState();
  for (int k = 0; k < 3; ++k) s[1 + cm_->cube_qpos + k] = position[k];
  return s;
}

std::unique_ptr<Task> CubeTask::Clone() const {
  std::unique_ptr<CubeTask> copy(new CubeTask(cm_));
  const Status s = copy->SetState(GetState());  // a valid state of the same model
  (void)s;
  return copy;
}

StatusOr<std::unique_ptr<Task>> NewCubeTask(const nlohmann::json& options) {
  if (!options.empty())
    return InvalidArgument("cube takes no task options, got " + options.dump());
  PRISM_ASSIGN_OR_RETURN(std::unique_ptr<CubeTask> task, CubeTask::Create());
  return std::unique_ptr<Task>(std::move(task));
}

std::unique_ptr<Expert> NewCubeExpert(const ExpertOptions& options) {
  return std::make_unique<CubeExpert>(options);
}

}  // namespace prism
