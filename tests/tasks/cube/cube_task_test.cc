// Cube task: registry, Reset, exact state replay, SetState validation, success test,
// IK, workspace clipping, action clipping and the observation layout.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

#include "common/tasks/cube/cube_task.h"
#include "common/tasks/cube/ik.h"
#include "common/tasks/expert.h"
#include "common/tasks/task.h"
#include "common/util/random.h"

namespace prism {
namespace {

std::unique_ptr<CubeTask> NewTask() {
  auto task = CubeTask::Create();
  EXPECT_TRUE(task.ok()) << task.status().ToString();
  return std::move(task).value();
}

bool BitEqual(const TaskState& a, const TaskState& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// n pseudo-random actions in [-1, 1]^5, the gripper toggling every 10 steps so the
// replay covers contact changes.
std::vector<float> RandomActions(uint64_t seed, int n) {
  std::vector<float> a(static_cast<size_t>(n) * CubeTask::kActionDim);
  FillUniform(DeriveKey({seed}), a.data(), a.size());
  for (size_t i = 0; i < a.size(); ++i) a[i] = 2.0f * a[i] - 1.0f;
  for (int t = 0; t < n; ++t) a[static_cast<size_t>(t) * 5 + 4] = (t / 10) % 2 ? 1.0f : -1.0f;
  return a;
}

std::vector<TaskState> RunActions(Task* task, const std::vector<float>& actions) {
  std::vector<TaskState> states;
  for (size_t i = 0; i < actions.size(); i += CubeTask::kActionDim) {
    task->Step(actions.data() + i);
    states.push_back(task->GetState());
  }
  return states;
}

// Drives the commanded pose to (target, yaw) and then holds it for `hold` steps.
void MoveTo(CubeTask* task, const Eigen::Vector3d& target, double yaw, int hold) {
  for (int t = 0; t < 40 + hold; ++t) {
    float a[5];
    const Eigen::Vector3d d = (target - task->CommandedPosition()) / CubeTask::kActionScale[0];
    for (int k = 0; k < 3; ++k) a[k] = static_cast<float>(std::clamp(d[k], -1.0, 1.0));
    a[3] = static_cast<float>(std::clamp((yaw - task->CommandedYaw()) / CubeTask::kActionScale[3], -1.0, 1.0));
    a[4] = -1.0f;
    task->Step(a);
  }
}

TEST(CubeTask, RegistryMakesTaskAndExpert) {
  auto task = MakeTask("cube");
  ASSERT_TRUE(task.ok()) << task.status().ToString();
  EXPECT_EQ((*task)->name(), "cube");
  EXPECT_EQ((*task)->action_dim(), 5);
  EXPECT_EQ((*task)->action_low(), Eigen::VectorXf::Constant(5, -1.0f));
  EXPECT_EQ((*task)->action_high(), Eigen::VectorXf::Constant(5, 1.0f));
  EXPECT_EQ((*task)->ObservationState().size(), 12u);
  auto expert = MakeExpert("cube", ExpertOptions{});
  ASSERT_TRUE(expert.ok()) << expert.status().ToString();
  EXPECT_NE(*expert, nullptr);
}

TEST(CubeTask, ResetIsAPureFunctionOfTheSeed) {
  auto a = NewTask(), b = NewTask();
  a->Reset(7);
  b->Step(RandomActions(1, 1).data());
  b->Reset(7);
  EXPECT_TRUE(BitEqual(a->GetState(), b->GetState()));
  b->Reset(8);
  EXPECT_FALSE(BitEqual(a->GetState(), b->GetState()));

  for (uint64_t seed = 0; seed < 20; ++seed) {
    a->Reset(seed);
    const Eigen::Vector3d cube = a->CubePosition();
    EXPECT_GE(cube.x(), CubeTask::kCubeSpawnLow.x());
    EXPECT_LE(cube.x(), CubeTask::kCubeSpawnHigh.x());
    EXPECT_GE(cube.y(), CubeTask::kCubeSpawnLow.y());
    EXPECT_LE(cube.y(), CubeTask::kCubeSpawnHigh.y());
    EXPECT_DOUBLE_EQ(cube.z(), CubeModel::kHalfCube);
    EXPECT_LT((a->EePosition() - CubeTask::kHomePosition).norm(), 1e-4);
    EXPECT_NEAR(a->GripperOpening(), 2 * CubeModel::kFingerTravel, 1e-12);
    EXPECT_EQ(a->GetState()[0], 0.0);  // time
  }
}

TEST(CubeTask, StateRoundTripReproducesTrajectoriesBitForBit) {
  auto task = NewTask();
  task->Reset(3);
  RunActions(task.get(), RandomActions(11, 15));  // get away from the reset state
  const TaskState s = task->GetState();
  ASSERT_EQ(static_cast<int>(s.size()), task->StateSize());
  const std::vector<float> actions = RandomActions(12, 40);

  const std::vector<TaskState> a = RunActions(task.get(), actions);
  ASSERT_TRUE(task->SetState(s).ok());
  EXPECT_TRUE(BitEqual(task->GetState(), s));
  const std::vector<TaskState> b = RunActions(task.get(), actions);

  auto fresh = MakeTask("cube");
  ASSERT_TRUE(fresh.ok());
  ASSERT_TRUE((*fresh)->SetState(s).ok());
  const std::vector<TaskState> c = RunActions(fresh->get(), actions);

  ASSERT_TRUE(task->SetState(s).ok());
  std::unique_ptr<Task> clone = task->Clone();
  EXPECT_TRUE(BitEqual(clone->GetState(), s));
  const std::vector<TaskState> d = RunActions(clone.get(), actions);

  ASSERT_EQ(a.size(), actions.size() / 5);
  for (size_t t = 0; t < a.size(); ++t) {
    EXPECT_TRUE(BitEqual(a[t], b[t])) << "same instance, step " << t;
    EXPECT_TRUE(BitEqual(a[t], c[t])) << "fresh instance, step " << t;
    EXPECT_TRUE(BitEqual(a[t], d[t])) << "clone, step " << t;
  }
  // The trajectory really moves things (not trivially equal).
  EXPECT_FALSE(BitEqual(a.front(), a.back()));
}

TEST(CubeTask, CloneIsIndependent) {
  auto task = NewTask();
  task->Reset(5);
  std::unique_ptr<Task> clone = task->Clone();
  const TaskState before = task->GetState();
  RunActions(clone.get(), RandomActions(2, 5));
  EXPECT_TRUE(BitEqual(task->GetState(), before));
  EXPECT_FALSE(BitEqual(clone->GetState(), before));
}

TEST(CubeTask, SetStateRejectsBadVectorsAndChangesNothing) {
  auto task = NewTask();
  task->Reset(1);
  const TaskState good = task->GetState();

  TaskState shorter(good.begin(), good.end() - 1);
  TaskState longer = good;
  longer.push_back(0.0);
  TaskState nan = good;
  nan[5] = std::nan("");
  TaskState inf = good;
  inf.back() = std::numeric_limits<double>::infinity();
  TaskState zero_quat = good;
  const int q = 1 + task->model().cube_qpos + 3;
  for (int k = 0; k < 4; ++k) zero_quat[q + k] = 0.0;

  for (const TaskState* bad : {&shorter, &longer, &nan, &inf, &zero_quat}) {
    const Status s = task->SetState(*bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
    EXPECT_TRUE(BitEqual(task->GetState(), good));
  }
  EXPECT_EQ(task->SetState({}).code(), StatusCode::kInvalidArgument);
}

TEST(CubeTask, SuccessTestOnHandBuiltStates) {
  auto task = NewTask();
  task->Reset(2);
  const Eigen::Vector3d goal_pos(0.45, 0.1, CubeModel::kHalfCube);
  task->SetCubePose(goal_pos, 0.3);
  const TaskState goal = task->GetState();
  EXPECT_TRUE(task->IsSuccess(goal));
  EXPECT_DOUBLE_EQ(task->Distance(goal), 0.0);

  const Eigen::Vector3d directions[] = {{1, 0, 0}, {0, -1, 0}, Eigen::Vector3d(1, 1, 0).normalized()};
  for (const Eigen::Vector3d& dir : directions) {
    task->SetCubePose(goal_pos + 0.039 * dir, -1.0);
    EXPECT_TRUE(task->IsSuccess(goal));
    EXPECT_NEAR(task->Distance(goal), 0.039, 1e-12);
    task->SetCubePose(goal_pos + 0.041 * dir, 0.0);
    EXPECT_FALSE(task->IsSuccess(goal));
    EXPECT_NEAR(task->Distance(goal), 0.041, 1e-12);
  }
  // The same through GoalStateWithCubeAt, and a malformed goal.
  task->SetCubePose(goal_pos, 0.0);
  EXPECT_TRUE(task->IsSuccess(task->GoalStateWithCubeAt(goal_pos + Eigen::Vector3d(0, 0.035, 0))));
  EXPECT_FALSE(task->IsSuccess(task->GoalStateWithCubeAt(goal_pos + Eigen::Vector3d(0, 0.045, 0))));
  EXPECT_FALSE(task->IsSuccess(TaskState(3, 0.0)));
  EXPECT_TRUE(std::isinf(task->Distance(TaskState(3, 0.0))));
}

TEST(CubeTask, IkSolverReachesTargetsAcrossTheWorkspace) {
  auto task = NewTask();
  const CubeModel& cm = task->model();
  mjData* scratch = mj_makeData(cm.model.get());
  const Eigen::Vector3d lo = CubeTask::kWorkspaceLow, hi = CubeTask::kWorkspaceHigh;
  int cases = 0;
  for (double fx : {0.0, 0.5, 1.0})
    for (double fy : {0.0, 0.5, 1.0})
      for (double fz : {0.0, 0.5, 1.0})
        for (double yaw : {-CubeTask::kMaxYaw, -0.7, 0.0, 1.2, CubeTask::kMaxYaw}) {
          const Eigen::Vector3d target = lo + Eigen::Vector3d(fx, fy, fz).cwiseProduct(hi - lo);
          ArmJoints q = cm.home_qpos;
          const IkResult r = SolveArmIk(cm, scratch, target, yaw, &q, 100);
          EXPECT_TRUE(r.converged) << target.transpose() << " yaw " << yaw << ": " << r.position_error;
          Eigen::Vector3d p;
          double got_yaw;
          ArmForwardKinematics(cm, scratch, q, &p, &got_yaw);
          EXPECT_LT((p - target).norm(), 1e-4) << target.transpose();
          EXPECT_NEAR(got_yaw, yaw, 1e-3) << target.transpose();
          ++cases;
        }
  EXPECT_EQ(cases, 135);
  mj_deleteData(scratch);
}

TEST(CubeTask, ArmTracksCommandedPosesWithin5mm) {
  auto task = NewTask();
  task->Reset(0);
  const std::pair<Eigen::Vector3d, double> targets[] = {
      {{0.3, 0.25, 0.05}, 0.8}, {{0.55, -0.3, 0.1}, -1.2}, {{0.45, 0.0, 0.3}, 0.0}, {{0.27, -0.1, 0.2}, 1.5}};
  for (const auto& [target, yaw] : targets) {
    MoveTo(task.get(), target, yaw, 10);
    EXPECT_LT((task->CommandedPosition() - target).norm(), 1e-9);
    EXPECT_LT((task->EePosition() - target).norm(), 0.005) << target.transpose() << " got "
                                                          << task->EePosition().transpose();
    EXPECT_NEAR(task->EeYaw(), yaw, 0.02);
  }
}

TEST(CubeTask, WorkspaceAndYawClipping) {
  auto task = NewTask();
  task->Reset(4);
  const float up[5] = {1, 1, 1, 1, -1};
  const float down[5] = {-1, -1, -1, -1, -1};
  for (int t = 0; t < 30; ++t) {
    task->Step(up);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(task->CommandedPosition()[k], CubeTask::kWorkspaceHigh[k]);
      EXPECT_GE(task->CommandedPosition()[k], CubeTask::kWorkspaceLow[k]);
    }
    EXPECT_LE(task->CommandedYaw(), CubeTask::kMaxYaw);
  }
  EXPECT_EQ(task->CommandedPosition(), CubeTask::kWorkspaceHigh);
  EXPECT_EQ(task->CommandedYaw(), CubeTask::kMaxYaw);
  EXPECT_LT((task->EePosition() - CubeTask::kWorkspaceHigh).norm(), 0.005);
  for (int t = 0; t < 30; ++t) task->Step(down);
  EXPECT_EQ(task->CommandedPosition(), CubeTask::kWorkspaceLow);
  EXPECT_EQ(task->CommandedYaw(), -CubeTask::kMaxYaw);
  EXPECT_LT((task->EePosition() - CubeTask::kWorkspaceLow).norm(), 0.005);
}

TEST(CubeTask, ActionsAreClippedAndNonFiniteValuesIgnored) {
  auto a = NewTask(), b = NewTask();
  a->Reset(6);
  b->Reset(6);
  const float big[5] = {5.0f, -3.0f, 2.0f, 9.0f, 4.0f};
  const float unit[5] = {1.0f, -1.0f, 1.0f, 1.0f, 1.0f};
  a->Step(big);
  b->Step(unit);
  EXPECT_TRUE(BitEqual(a->GetState(), b->GetState()));
  const float nan[5] = {std::nanf(""), 0.0f, std::numeric_limits<float>::infinity(), 0.0f, 1.0f};
  const float zero[5] = {0.0f, 0.0f, 0.0f, 0.0f, 1.0f};
  a->Step(nan);
  b->Step(zero);
  EXPECT_TRUE(BitEqual(a->GetState(), b->GetState()));
}

TEST(CubeTask, RestingCubeStaysPutAndObservationMatchesAccessors) {
  auto task = NewTask();
  task->Reset(9);
  const Eigen::Vector3d start = task->CubePosition();
  const float hold[5] = {0, 0, 0, 0, -1};
  for (int t = 0; t < 40; ++t) task->Step(hold);
  EXPECT_LT((task->CubePosition() - start).norm(), 0.001);
  EXPECT_LT((task->EePosition() - CubeTask::kHomePosition).norm(), 0.001);

  const std::vector<float> obs = task->ObservationState();
  ASSERT_EQ(obs.size(), 12u);
  const Eigen::Vector3d ee = task->EePosition(), cube = task->CubePosition();
  const Eigen::Vector4d q = task->CubeQuaternion();
  const double expected[12] = {ee.x(), ee.y(), ee.z(), task->EeYaw(), task->GripperOpening(), cube.x(),
                               cube.y(), cube.z(), q[0], q[1], q[2], q[3]};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(obs[i], static_cast<float>(expected[i])) << i;
}

}  // namespace
}  // namespace prism
