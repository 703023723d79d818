// PushT task: determinism, quasi-static physics, success tests, rendering, registry.
#include "common/tasks/pusht/pusht_task.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "common/tasks/expert.h"
#include "common/util/random.h"

namespace prism {
namespace {

using namespace pusht;
constexpr double kPi = std::numbers::pi;

// Random actions from the counter RNG, biased towards the block every other step
// so that trajectories contain contacts.
std::vector<TaskState> RunActions(PushTTask& task, int steps, uint64_t key) {
  std::vector<TaskState> states;
  for (int t = 0; t < steps; ++t) {
    float u[2];
    FillUniform(DeriveKey({key, static_cast<uint64_t>(t)}), u, 2);
    float a[2] = {2 * u[0] - 1, 2 * u[1] - 1};
    if (t % 2 == 0) {
      const TaskState s = task.GetState();
      a[0] = static_cast<float>(std::clamp((s[kBlockX] - s[kAgentX]) / 100.0, -1.0, 1.0));
      a[1] = static_cast<float>(std::clamp((s[kBlockY] + 45 - s[kAgentY]) / 100.0, -1.0, 1.0));
    }
    task.Step(a);
    states.push_back(task.GetState());
  }
  return states;
}

TaskState Make(double ax, double ay, double bx, double by, double angle, double vx = 0, double vy = 0) {
  return {ax, ay, bx, by, angle, vx, vy};
}

TEST(PushT, RegistryMakesTheTask) {
  auto task = MakeTask("pusht");
  ASSERT_TRUE(task.ok()) << task.status().ToString();
  EXPECT_EQ((*task)->name(), "pusht");
  EXPECT_EQ((*task)->action_dim(), 2);
  EXPECT_EQ((*task)->action_low(), Eigen::VectorXf::Constant(2, -1.0f));
  EXPECT_EQ((*task)->action_high(), Eigen::VectorXf::Constant(2, 1.0f));
  auto expert = MakeExpert("pusht", ExpertOptions{});
  ASSERT_TRUE(expert.ok());
  EXPECT_NE(expert->get(), nullptr);
}

TEST(PushT, ResetIsDeterministicPerSeedAndInRange) {
  PushTTask a, b;
  std::vector<TaskState> seen;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    a.Reset(seed);
    b.Reset(seed);
    const TaskState s = a.GetState();
    EXPECT_EQ(s, b.GetState());
    ASSERT_EQ(s.size(), static_cast<size_t>(kStateSize));
    EXPECT_GE(s[kAgentX], 50); EXPECT_LT(s[kAgentX], 450);
    EXPECT_GE(s[kAgentY], 50); EXPECT_LT(s[kAgentY], 450);
    EXPECT_GE(s[kBlockX], 100); EXPECT_LT(s[kBlockX], 400);
    EXPECT_GE(s[kBlockY], 100); EXPECT_LT(s[kBlockY], 400);
    EXPECT_GE(s[kBlockAngle], -kPi); EXPECT_LT(s[kBlockAngle], kPi);
    EXPECT_EQ(s[kAgentVx], 0.0); EXPECT_EQ(s[kAgentVy], 0.0);
    // The agent never starts overlapping the block, nor the block a wall (inner faces 7 and 504).
    EXPECT_GT(DistanceToBlock(a.block_pose(), s[kAgentX], s[kAgentY]), kAgentRadius);
    for (const auto& v : BlockOutline(a.block_pose()))
      for (double c : v) EXPECT_TRUE(c > 7 && c < 504) << c;
    for (const TaskState& other : seen) EXPECT_NE(s, other);
    seen.push_back(s);
  }
}

TEST(PushT, StateRoundTripReproducesTrajectoriesBitForBit) {
  PushTTask task;
  task.Reset(7);
  RunActions(task, 5, 99);  // start mid-episode
  const TaskState start = task.GetState();
  const std::vector<TaskState> a = RunActions(task, 60, 1234);
  ASSERT_TRUE(task.SetState(start).ok());
  EXPECT_EQ(task.GetState(), start);
  const std::vector<TaskState> b = RunActions(task, 60, 1234);
  PushTTask fresh;
  ASSERT_TRUE(fresh.SetState(start).ok());
  const std::vector<TaskState> c = RunActions(fresh, 60, 1234);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  // The trajectory did push the block (so contacts were part of the round trip).
  EXPECT_NE(a.back()[kBlockX], start[kBlockX]);
}

TEST(PushT, CloneIsAnIndependentCopy) {
  PushTTask task;
  task.Reset(3);
  auto clone = task.Clone();
  EXPECT_EQ(clone->GetState(), task.GetState());
  const float push[2] = {1.0f, 0.0f};
  clone->Step(push);
  EXPECT_NE(clone->GetState(), task.GetState());
  task.Step(push);
  EXPECT_EQ(clone->GetState(), task.GetState());
}

TEST(PushT, SettleAfterSetStateIsOneSubstepAtTheAgentsVelocity) {
  // The reference's _set_state runs one physics substep (dt = 0.01) after writing the state.
  PushTTask task;
  // At rest: nothing moves, bit for bit.
  const TaskState rest = Make(100, 100, 300, 300, 0.3);
  ASSERT_TRUE(task.SetState(rest).ok());
  task.SettleAfterSetState();
  EXPECT_EQ(task.GetState(), rest);
  // Moving, away from the block: the agent moves by v * dt, its velocity kept (no PD update), the block still.
  const TaskState moving = Make(100, 100, 300, 300, 0.3, 50, -20);
  ASSERT_TRUE(task.SetState(moving).ok());
  task.SettleAfterSetState();
  const TaskState after = task.GetState();
  EXPECT_DOUBLE_EQ(after[kAgentX], 100.5);
  EXPECT_DOUBLE_EQ(after[kAgentY], 99.8);
  EXPECT_EQ(after[kAgentVx], 50.0);
  EXPECT_EQ(after[kAgentVy], -20.0);
  for (int i : {kBlockX, kBlockY, kBlockAngle}) EXPECT_EQ(after[i], moving[i]) << i;
  // At rest touching the block: still nothing moves, bit for bit.
  const TaskState touching = Make(256, 256 - kAgentRadius - 0.2, 256, 256, 0.0);
  ASSERT_TRUE(task.SetState(touching).ok());
  task.SettleAfterSetState();
  EXPECT_EQ(task.GetState(), touching);
  // Moving into the block from touching distance: the substep pushes it.
  const TaskState pushing = Make(256, 256 - kAgentRadius - 0.2, 256, 256, 0.0, 0, 300);
  ASSERT_TRUE(task.SetState(pushing).ok());
  task.SettleAfterSetState();
  EXPECT_GT(task.GetState()[kBlockY], 256.0);
}

TEST(PushT, PushedBlockMovesThenStaysStill) {
  PushTTask task;
  // Block upright at the centre, agent just above the bar's top edge (y = 256).
  ASSERT_TRUE(task.SetState(Make(256, 256 - kAgentRadius - 5, 256, 256, 0.0)).ok());
  const float down[2] = {0.0f, 0.4f};
  for (int t = 0; t < 6; ++t) task.Step(down);
  const TaskState pushed = task.GetState();
  EXPECT_GT(pushed[kBlockY], 266.0);                 // it moved with the agent
  EXPECT_NEAR(pushed[kBlockX], 256.0, 1.0);          // a centred push moves it straight
  EXPECT_NEAR(pushed[kBlockAngle], 0.0, 0.02);
  // The agent rests on the surface (Box2D allows 0.5 px of penetration).
  EXPECT_NEAR(DistanceToBlock(task.block_pose(), pushed[kAgentX], pushed[kAgentY]), kAgentRadius, 1.0);
  // Back off, then wait: nothing pushes the block, so it keeps its pose exactly.
  const float up[2] = {0.0f, -1.0f};
  for (int t = 0; t < 4; ++t) task.Step(up);
  const TaskState released = task.GetState();
  EXPECT_GT(DistanceToBlock(task.block_pose(), released[kAgentX], released[kAgentY]), kAgentRadius + 10);
  const float still[2] = {0.0f, 0.0f};
  for (int t = 0; t < 20; ++t) task.Step(still);
  const TaskState later = task.GetState();
  for (int i : {kBlockX, kBlockY, kBlockAngle}) EXPECT_EQ(later[i], released[i]) << i;
}

TEST(PushT, OffCentrePushTurnsTheBlock) {
  PushTTask task;
  // Push down on the bar's right end: the T turns (positive angle is clockwise on screen).
  ASSERT_TRUE(task.SetState(Make(256 + 50, 256 - kAgentRadius - 5, 256, 256, 0.0)).ok());
  const float down[2] = {0.0f, 0.4f};
  for (int t = 0; t < 6; ++t) task.Step(down);
  EXPECT_GT(task.GetState()[kBlockAngle], 0.05);
}

TEST(PushT, UnpushedBlockNeverMoves) {
  PushTTask task;
  const TaskState start = Make(60, 60, 300, 300, 1.0);
  ASSERT_TRUE(task.SetState(start).ok());
  const float wander[2][2] = {{0.5f, -0.3f}, {-0.5f, 0.3f}};
  for (int t = 0; t < 30; ++t) task.Step(wander[t % 2]);
  for (int i : {kBlockX, kBlockY, kBlockAngle}) EXPECT_EQ(task.GetState()[i], start[i]);
}

TEST(PushT, WallsStopTheBlock) {
  PushTTask task;
  // The T lies on its side (stem pointing +x, bar's back at x = 200); the agent
  // pushes the stem's end left until the bar reaches the left wall (inner face x = 7).
  ASSERT_TRUE(task.SetState(Make(200 + 120 + kAgentRadius + 5, 285, 200, 285, -kPi / 2)).ok());
  const float left[2] = {-0.3f, 0.0f};
  int t = 0;
  for (; t < 60 && task.block_pose().x > 12.0; ++t) task.Step(left);
  EXPECT_LT(t, 60);  // it was pushed all the way
  for (int k = 0; k < 2; ++k) task.Step(left);  // keep pressing a little
  for (const auto& v : BlockOutline(task.block_pose())) EXPECT_GT(v[0], 6.0);
}

TEST(PushT, StepExecutesActionsUnclippedByDefaultAndIgnoresNonFinite) {
  // The reference clips nothing: target = position + 100 * action for any action.
  PushTTask a, b;
  a.Reset(11);
  b.Reset(11);
  const float big[2] = {5.0f, -7.0f}, unit[2] = {1.0f, -1.0f};
  a.Step(big);
  b.Step(unit);
  EXPECT_NE(a.GetState(), b.GetState());
  EXPECT_GT(a.GetState()[kAgentX] - b.GetState()[kAgentX], 1.0);  // 5 > 1: further to the right
  const float nan[2] = {std::numeric_limits<float>::quiet_NaN(), 0.5f}, zero_x[2] = {0.0f, 0.5f};
  PushTTask c, d;
  c.Reset(12);
  d.Reset(12);
  c.Step(nan);
  d.Step(zero_x);
  EXPECT_EQ(c.GetState(), d.GetState());
}

TEST(PushT, ClipActionsOptionClipsToTheUnitBox) {
  PushTOptions o;
  o.clip_actions = true;
  PushTTask a(o), b(o);
  a.Reset(11);
  b.Reset(11);
  const float big[2] = {5.0f, -7.0f}, unit[2] = {1.0f, -1.0f};
  a.Step(big);
  b.Step(unit);
  EXPECT_EQ(a.GetState(), b.GetState());
  const float nan[2] = {std::numeric_limits<float>::quiet_NaN(), 0.5f}, zero_x[2] = {0.0f, 0.5f};
  a.Step(nan);
  b.Step(zero_x);
  EXPECT_EQ(a.GetState(), b.GetState());
}

TEST(PushT, OptionsParseRoundTripAndSurviveClone) {
  auto t = MakeTask("pusht", {{"friction", 1.0}, {"clip_actions", true}});
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ((*t)->options(), (nlohmann::json{{"friction", 1.0}, {"clip_actions", true}}));
  EXPECT_EQ((*t)->Clone()->options(), (*t)->options());
  auto def = MakeTask("pusht");
  ASSERT_TRUE(def.ok());
  EXPECT_EQ((*def)->options(), (nlohmann::json{{"friction", 0.0}, {"clip_actions", false}}));  // the reference's
  auto unknown = MakeTask("pusht", {{"frition", 1.0}});
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("frition"), std::string::npos);
  EXPECT_FALSE(MakeTask("pusht", {{"friction", -1.0}}).ok());
  EXPECT_FALSE(MakeTask("pusht", {{"friction", "high"}}).ok());
  EXPECT_FALSE(MakeTask("pusht", {{"clip_actions", 1}}).ok());
  EXPECT_FALSE(MakeTask("pusht", nlohmann::json::array()).ok());
  EXPECT_FALSE(MakeTask("cube", {{"friction", 1.0}}).ok());
}

TEST(PushT, ContactFrictionChangesAnObliquePush) {
  // The agent sweeps along the bar's top edge while pressing into it: with friction the
  // tangential motion drags the block along, without it only the normal push acts.
  TaskState s(kStateSize, 0.0);
  s[kBlockX] = 256, s[kBlockY] = 256, s[kBlockAngle] = 0;
  s[kAgentX] = 200, s[kAgentY] = 256 - kAgentRadius - 3;
  PushTOptions with;
  with.friction = 1.0;
  PushTTask f1(with), f0;
  ASSERT_TRUE(f1.SetState(s).ok());
  ASSERT_TRUE(f0.SetState(s).ok());
  const float push[2] = {0.6f, 0.3f};
  for (int i = 0; i < 5; ++i) {
    f1.Step(push);
    f0.Step(push);
  }
  const double dx1 = f1.GetState()[kBlockX] - 256, dx0 = f0.GetState()[kBlockX] - 256;
  EXPECT_GT(std::abs(f0.GetState()[kBlockY] - 256), 1.0);  // pushed down in both
  EXPECT_GT(dx1, dx0 + 1.0) << "friction 1 drags the block along x more than friction 0";
}

TEST(PushT, SetStateRejectsBadVectorsAndKeepsTheState) {
  PushTTask task;
  task.Reset(5);
  const TaskState before = task.GetState();
  EXPECT_EQ(task.SetState({}).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task.SetState(TaskState(6, 1.0)).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task.SetState(TaskState(8, 1.0)).code(), StatusCode::kInvalidArgument);
  TaskState bad = before;
  bad[kBlockAngle] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(task.SetState(bad).code(), StatusCode::kInvalidArgument);
  bad = before;
  bad[kAgentVy] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(task.SetState(bad).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task.GetState(), before);
}

TEST(PushT, ObservationStateIsTheStateAsFloats) {
  PushTTask task;
  task.Reset(2);
  const float a[2] = {0.3f, 0.7f};
  task.Step(a);
  const TaskState s = task.GetState();
  const std::vector<float> obs = task.ObservationState();
  ASSERT_EQ(obs.size(), static_cast<size_t>(kStateSize));
  for (int i = 0; i < kStateSize; ++i) EXPECT_EQ(obs[i], static_cast<float>(s[i]));
  EXPECT_NE(s[kAgentVx], 0.0);  // the agent moved, so the velocity is part of the state
}

TEST(PushT, WrapAngle) {
  EXPECT_DOUBLE_EQ(WrapAngle(0.5), 0.5);
  EXPECT_NEAR(WrapAngle(2 * kPi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(WrapAngle(-2 * kPi - 0.5), -0.5, 1e-12);
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), -kPi);  // [-pi, pi)
  for (double a : {-100.0, -kPi, -1e-300, 3.0, 7.0, 1e6}) {
    EXPECT_GE(WrapAngle(a), -kPi);
    EXPECT_LT(WrapAngle(a), kPi);
  }
}

// Success: pixel norm over (agent x, y, block x, y) < 20 and wrapped angle difference < pi/9.
TEST(PushT, SuccessPositionThreshold) {
  const TaskState goal = Make(200, 300, 256, 256, kPi / 4);
  PushTTask task;
  auto success = [&](const TaskState& s) {
    EXPECT_TRUE(task.SetState(s).ok());
    return task.IsSuccess(goal);
  };
  EXPECT_TRUE(success(goal));
  EXPECT_TRUE(success(Make(200 + 19.99, 300, 256, 256, kPi / 4)));
  EXPECT_FALSE(success(Make(200 + 20.01, 300, 256, 256, kPi / 4)));
  EXPECT_TRUE(success(Make(200, 300, 256, 256 - 19.99, kPi / 4)));
  EXPECT_FALSE(success(Make(200, 300, 256, 256 - 20.01, kPi / 4)));
  // The norm combines all four: 12^2 + 15.95^2 < 400 < 12^2 + 16.05^2.
  EXPECT_TRUE(success(Make(212, 300, 256, 256 + 15.95, kPi / 4)));
  EXPECT_FALSE(success(Make(212, 300, 256, 256 + 16.05, kPi / 4)));
  // Velocities do not count.
  EXPECT_TRUE(success(Make(200, 300, 256, 256, kPi / 4, 300, -300)));
}

TEST(PushT, SuccessAngleThresholdAndWrapAround) {
  PushTTask task;
  auto success = [&](double angle, double goal_angle) {
    EXPECT_TRUE(task.SetState(Make(100, 100, 256, 256, angle)).ok());
    return task.IsSuccess(Make(100, 100, 256, 256, goal_angle));
  };
  const double eps = 1e-6;
  EXPECT_TRUE(success(kPi / 4 + kPi / 9 - eps, kPi / 4));
  EXPECT_FALSE(success(kPi / 4 + kPi / 9 + eps, kPi / 4));
  EXPECT_TRUE(success(kPi / 4 - kPi / 9 + eps, kPi / 4));
  EXPECT_FALSE(success(kPi / 4 - kPi / 9 - eps, kPi / 4));
  // Across +-pi: the wrapped difference counts, not the raw one.
  EXPECT_TRUE(success(-kPi + 0.1, kPi - 0.1));               // 0.2 apart
  EXPECT_TRUE(success(kPi - 0.2, -kPi + kPi / 9 - 0.2 - eps));
  EXPECT_FALSE(success(kPi - 0.2, -kPi + kPi / 9 - 0.2 + eps));
  EXPECT_TRUE(success(kPi / 4 + 2 * kPi, kPi / 4));          // a full turn is no difference
  EXPECT_TRUE(success(kPi / 4 - 4 * kPi + kPi / 9 - eps, kPi / 4));
}

TEST(PushT, BlockPoseTestIgnoresTheAgent) {
  auto reached = [](double bx, double by, double angle) { return BlockPoseReached(Make(20, 480, bx, by, angle)); };
  EXPECT_TRUE(reached(256, 256, kPi / 4));
  EXPECT_TRUE(reached(256 + 19.99, 256, kPi / 4));
  EXPECT_FALSE(reached(256 + 20.01, 256, kPi / 4));
  EXPECT_TRUE(reached(256 + 14, 256 - 14.2, kPi / 4));   // norm 19.94
  EXPECT_FALSE(reached(256 + 14, 256 - 14.3, kPi / 4));  // norm 20.01
  EXPECT_TRUE(reached(256, 256, kPi / 4 + kPi / 9 - 1e-6));
  EXPECT_FALSE(reached(256, 256, kPi / 4 + kPi / 9 + 1e-6));
  EXPECT_TRUE(reached(256, 256, kPi / 4 - 2 * kPi));
  // Wrap-around against another goal angle near pi.
  EXPECT_TRUE(BlockPoseReached(Make(0, 0, 10, 10, -kPi + 0.1), BlockPose{10, 10, kPi - 0.2}));
  EXPECT_FALSE(BlockPoseReached(Make(0, 0, 10, 10, -kPi + 0.2), BlockPose{10, 10, kPi - 0.2}));
  EXPECT_FALSE(BlockPoseReached(TaskState(3, 0.0)));
}

TEST(PushT, DistanceIsPixelNormPlusWeightedAngle) {
  PushTTask task;
  ASSERT_TRUE(task.SetState(Make(103, 104, 256, 256, kPi - 0.05)).ok());
  const TaskState goal = Make(100, 100, 256, 256, -kPi + 0.05);
  EXPECT_NEAR(task.Distance(goal), 5.0 + kAngleWeight * 0.1, 1e-9);
  ASSERT_TRUE(task.SetState(goal).ok());
  EXPECT_EQ(task.Distance(goal), 0.0);
}

TEST(PushT, RenderIsDeterministicAndFollowsTheBlock) {
  PushTTask task;
  ASSERT_TRUE(task.SetState(Make(100, 400, 256, 200, 0.3)).ok());
  for (int size : {64, 96, 224}) {
    Image a, b;
    ASSERT_TRUE(task.Render(size, &a).ok());
    ASSERT_TRUE(task.Render(size, &b).ok());
    EXPECT_EQ(a.height, size);
    EXPECT_EQ(a.width, size);
    ASSERT_EQ(a.rgb.size(), static_cast<size_t>(size * size * 3));
    EXPECT_EQ(a.rgb, b.rgb);
  }
  Image before, after;
  ASSERT_TRUE(task.Render(96, &before).ok());
  ASSERT_TRUE(task.SetState(Make(100, 400, 260, 200, 0.3)).ok());
  ASSERT_TRUE(task.Render(96, &after).ok());
  EXPECT_NE(before.rgb, after.rgb);
}

TEST(PushT, RenderColoursAreRgb) {
  PushTTask task;
  ASSERT_TRUE(task.SetState(Make(100, 400, 256, 200, 0.0)).ok());
  Image img;
  ASSERT_TRUE(task.Render(128, &img).ok());
  const double px = 128.0 / 512.0;
  const uint8_t* agent = img.pixel(static_cast<int>(400 * px), static_cast<int>(100 * px));
  EXPECT_GT(agent[2], agent[0] + 100);  // blue disc: B well above R
  const uint8_t* block = img.pixel(static_cast<int>(215 * px), static_cast<int>(256 * px));  // inside the bar
  EXPECT_EQ(block[0], 119);
  EXPECT_EQ(block[1], 136);
  EXPECT_EQ(block[2], 153);
  const uint8_t* empty = img.pixel(static_cast<int>(100 * px), static_cast<int>(400 * px));
  EXPECT_EQ(empty[0], 255);
  EXPECT_EQ(empty[1], 255);
  EXPECT_EQ(empty[2], 255);
  const uint8_t* wall = img.pixel(static_cast<int>(256 * px), 1);  // the left wall band, x in [3, 7]
  EXPECT_LT(wall[0], 240);
  EXPECT_EQ(wall[0], wall[2]);  // grey
}

TEST(PushT, RenderRejectsBadSizesAndDebugDrawsTheGoal) {
  PushTTask task;
  task.Reset(1);
  Image img;
  EXPECT_EQ(task.Render(0, &img).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task.Render(-5, &img).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task.Render(100000, &img).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(task.SetState(Make(450, 450, 120, 120, 0.0)).ok());  // block and agent away from the goal
  Image plain, debug;
  ASSERT_TRUE(task.Render(96, &plain).ok());
  ASSERT_TRUE(task.RenderDebug(96, &debug).ok());
  EXPECT_NE(plain.rgb, debug.rgb);
  // The goal T's stem centre: body (0, 75) at (256, 256) turned by pi/4 is about (203, 309).
  const double px = 96 / 512.0;
  const uint8_t* goal = debug.pixel(static_cast<int>(309 * px), static_cast<int>(203 * px));
  EXPECT_GT(goal[1], goal[0] + 40);  // green
  const uint8_t* same = plain.pixel(static_cast<int>(309 * px), static_cast<int>(203 * px));
  EXPECT_EQ(same[0], 255);  // no goal in the observation
}

}  // namespace
}  // namespace prism
