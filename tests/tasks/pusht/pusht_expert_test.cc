// PushT expert: success rate on a seeded sample, determinism, noise.
#include "common/tasks/pusht/pusht_expert.h"

#include <gtest/gtest.h>

#include <vector>

#include "common/tasks/pusht/pusht_task.h"

namespace prism {
namespace {

constexpr int kMaxSteps = 300;

// Runs one expert episode from Reset(seed); returns the actions and writes whether it succeeded.
std::vector<float> Episode(uint64_t seed, double noise, bool* success) {
  PushTTask task;
  task.Reset(seed);
  ExpertOptions options;
  options.action_noise = noise;
  PushTExpert expert(options);
  expert.Begin(task, seed);
  std::vector<float> actions;
  float a[2];
  for (int t = 0; t < kMaxSteps && expert.Act(task, a); ++t) {
    actions.insert(actions.end(), a, a + 2);
    task.Step(a);
  }
  *success = expert.Succeeded(task);
  EXPECT_EQ(*success, pusht::BlockPoseReached(task.GetState()));
  return actions;
}

TEST(PushTExpert, ReachesTheGoalPoseOnASeededSample) {
  constexpr int kEpisodes = 20;
  int successes = 0;
  for (uint64_t seed = 0; seed < kEpisodes; ++seed) {
    bool ok = false;
    Episode(seed, 0.0, &ok);
    successes += ok;
  }
  EXPECT_GE(successes, 18) << successes << " / " << kEpisodes;  // 200 / 200 on seeds 0..199
}

TEST(PushTExpert, IsDeterministicAndNoiseFollowsTheSeed) {
  bool ok = false;
  const std::vector<float> a = Episode(3, 0.0, &ok), b = Episode(3, 0.0, &ok);
  EXPECT_EQ(a, b);
  const std::vector<float> n1 = Episode(3, 0.1, &ok), n2 = Episode(3, 0.1, &ok);
  EXPECT_EQ(n1, n2);
  EXPECT_NE(n1, a);
  for (float v : n1) {
    EXPECT_GE(v, -1.0f);
    EXPECT_LE(v, 1.0f);
  }
}

TEST(PushTExpert, StopsOnceTheBlockIsAtTheGoal) {
  PushTTask task;
  ASSERT_TRUE(task.SetState({100, 100, 256, 256, pusht::kGoalPose.angle, 0, 0}).ok());
  PushTExpert expert(ExpertOptions{});
  expert.Begin(task, 0);
  float a[2] = {0.5f, 0.5f};
  EXPECT_FALSE(expert.Act(task, a));
  EXPECT_TRUE(expert.Succeeded(task));
  EXPECT_EQ(expert.GoalVector(), (std::vector<double>{256, 256, pusht::kGoalPose.angle}));
}

}  // namespace
}  // namespace prism
