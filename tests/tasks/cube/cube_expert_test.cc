// Cube expert: success rate on a seeded sample, determinism, goal and termination.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "common/tasks/cube/cube_expert.h"
#include "common/tasks/cube/cube_task.h"

namespace prism {
namespace {

constexpr int kMaxSteps = 200;

struct Episode {
  bool success = false;
  int done_at = -1;  // first step at which Act returned false
  std::vector<float> actions;
};

Episode RunEpisode(CubeTask* task, Expert* expert, uint64_t seed) {
  task->Reset(seed);
  expert->Begin(*task, seed);
  Episode e;
  float a[CubeTask::kActionDim];
  for (int t = 0; t < kMaxSteps; ++t) {
    const bool more = expert->Act(*task, a);
    e.actions.insert(e.actions.end(), a, a + CubeTask::kActionDim);
    if (!more) {
      e.done_at = t;
      break;
    }
    task->Step(a);
  }
  e.success = expert->Succeeded(*task);
  return e;
}

std::unique_ptr<CubeTask> NewTask() {
  auto task = CubeTask::Create();
  EXPECT_TRUE(task.ok()) << task.status().ToString();
  return std::move(task).value();
}

TEST(CubeExpert, PlacesTheCubeWithNoise) {
  auto task = NewTask();
  auto expert = MakeExpert("cube", ExpertOptions{.action_noise = 0.1});
  ASSERT_TRUE(expert.ok());
  constexpr int kEpisodes = 16;
  int successes = 0;
  for (uint64_t seed = 0; seed < kEpisodes; ++seed) {
    const Episode e = RunEpisode(task.get(), expert->get(), seed);
    successes += e.success;
    EXPECT_TRUE(e.success) << "seed " << seed;
    // Succeeded() is the task's own test against a goal state with the cube at the target.
    const std::vector<double> g = (*expert)->GoalVector();
    EXPECT_EQ(e.success, task->IsSuccess(task->GoalStateWithCubeAt(Eigen::Vector3d(g[0], g[1], g[2]))));
  }
  EXPECT_GE(successes, kEpisodes * 9 / 10);
}

TEST(CubeExpert, EpisodesArePureFunctionsOfTheSeed) {
  auto task = NewTask();
  CubeExpert a(ExpertOptions{.action_noise = 0.1}), b(ExpertOptions{.action_noise = 0.1});
  const Episode ea = RunEpisode(task.get(), &a, 21);
  const Episode eb = RunEpisode(task.get(), &b, 21);
  EXPECT_EQ(ea.actions, eb.actions);
  EXPECT_EQ(a.GoalVector(), b.GoalVector());
  b.Begin(*task, 22);
  EXPECT_NE(a.GoalVector(), b.GoalVector());
}

// The state round trip while the cube is squeezed and carried (many finger contacts),
// on the same instance and on a fresh one.
TEST(CubeExpert, ReplayFromAStateMidGraspIsBitExact) {
  auto task = NewTask();
  CubeExpert expert(ExpertOptions{.action_noise = 0.1});
  task->Reset(3);
  expert.Begin(*task, 3);
  float a[CubeTask::kActionDim];
  while (expert.phase() != CubeExpert::Phase::kLift) {
    ASSERT_TRUE(expert.Act(*task, a));
    task->Step(a);
  }
  const TaskState s = task->GetState();
  std::vector<float> actions;
  std::vector<TaskState> first;
  double highest = 0.0;
  for (int t = 0; t < 20; ++t) {
    expert.Act(*task, a);
    actions.insert(actions.end(), a, a + CubeTask::kActionDim);
    task->Step(a);
    first.push_back(task->GetState());
    highest = std::max(highest, task->CubePosition().z());
  }
  EXPECT_GT(highest, CubeModel::kHalfCube + 0.05);  // the replayed span lifts the cube

  auto fresh = NewTask();
  ASSERT_TRUE(fresh->SetState(s).ok());
  ASSERT_TRUE(task->SetState(s).ok());
  for (int t = 0; t < 20; ++t) {
    task->Step(actions.data() + CubeTask::kActionDim * t);
    fresh->Step(actions.data() + CubeTask::kActionDim * t);
    EXPECT_TRUE(task->GetState() == first[t]) << "same instance, step " << t;
    EXPECT_TRUE(fresh->GetState() == first[t]) << "fresh instance, step " << t;
  }
}

TEST(CubeExpert, GoalOnTheTableAndDoneAfterRetreat) {
  auto task = NewTask();
  CubeExpert expert(ExpertOptions{});
  for (uint64_t seed = 0; seed < 3; ++seed) {
    const Episode e = RunEpisode(task.get(), &expert, 100 + seed);
    const std::vector<double> g = expert.GoalVector();
    ASSERT_EQ(g.size(), 3u);
    EXPECT_GE(g[0], CubeExpert::kTargetLow.x());
    EXPECT_LE(g[0], CubeExpert::kTargetHigh.x());
    EXPECT_GE(g[1], CubeExpert::kTargetLow.y());
    EXPECT_LE(g[1], CubeExpert::kTargetHigh.y());
    EXPECT_DOUBLE_EQ(g[2], CubeModel::kHalfCube);
    EXPECT_TRUE(e.success);
    ASSERT_GT(e.done_at, 0) << "the expert never finished";
    EXPECT_EQ(expert.phase(), CubeExpert::Phase::kDone);
    // Done means open and clear of the cube.
    EXPECT_GT(task->GripperOpening(), 0.06);
    EXPECT_GT(task->EePosition().z(), task->CubePosition().z() + 0.05);
    float a[5];
    EXPECT_FALSE(expert.Act(*task, a));
  }
}

}  // namespace
}  // namespace prism
