// Cube rendering: headless GL, determinism, orientation, sizes, threads.
// Where no GL context can be made these fail with the renderer's Status message.
#include <gtest/gtest.h>

#include <cstring>
#include <thread>

#include "common/tasks/cube/cube_task.h"

namespace prism {
namespace {

std::unique_ptr<CubeTask> NewTask(uint64_t seed) {
  auto task = CubeTask::Create();
  EXPECT_TRUE(task.ok()) << task.status().ToString();
  task.value()->Reset(seed);
  return std::move(task).value();
}

// Mean of one colour channel over a band of rows.
double MeanChannel(const Image& im, int row_begin, int row_end, int channel) {
  double sum = 0.0;
  for (int y = row_begin; y < row_end; ++y)
    for (int x = 0; x < im.width; ++x) sum += im.pixel(y, x)[channel];
  return sum / ((row_end - row_begin) * im.width);
}

TEST(CubeRender, SameStateGivesSameBytes) {
  auto task = NewTask(1);
  Image a, b;
  ASSERT_TRUE(task->Render(96, &a).ok()) << task->Render(96, &a).ToString();
  ASSERT_TRUE(task->Render(96, &b).ok());
  EXPECT_EQ(a.rgb, b.rgb);

  // Another instance (its own GL context) in the same state draws the same picture.
  std::unique_ptr<Task> clone = task->Clone();
  Image c;
  ASSERT_TRUE(clone->Render(96, &c).ok());
  EXPECT_EQ(a.rgb, c.rgb);
}

TEST(CubeRender, RecycledContextsDrawTheSameBytes) {
  // Each clone below takes the GL context the previous one gave back (cube_renderer.h), after it drew
  // another state; every clone must still draw exactly what a fresh context draws. (ctest runs each test
  // in its own process, so `expected` comes from a freshly made context.)
  auto task = NewTask(6);
  Image expected;
  ASSERT_TRUE(task->Render(64, &expected).ok()) << task->Render(64, &expected).ToString();
  const TaskState state = task->GetState();
  const float action[5] = {0.8f, 0.4f, -0.6f, 0.3f, -1.0f};
  for (int round = 0; round < 4; ++round) {
    std::unique_ptr<Task> clone = task->Clone();
    for (int t = 0; t <= round; ++t) clone->Step(action);
    Image other, again;
    ASSERT_TRUE(clone->Render(96, &other).ok());  // another state and size first
    ASSERT_TRUE(clone->SetState(state).ok());
    ASSERT_TRUE(clone->Render(64, &again).ok());
    EXPECT_EQ(again.rgb, expected.rgb) << "round " << round;
  }
}

TEST(CubeRender, PictureChangesWhenTheCubeMoves) {
  auto task = NewTask(2);
  Image before, after;
  ASSERT_TRUE(task->Render(64, &before).ok()) << task->Render(64, &before).ToString();
  Eigen::Vector3d p = task->CubePosition();
  p.y() += p.y() > 0 ? -0.1 : 0.1;
  task->SetCubePose(p, 0.0);
  ASSERT_TRUE(task->Render(64, &after).ok());
  EXPECT_NE(before.rgb, after.rgb);
}

TEST(CubeRender, SizesAndRowOrder) {
  auto task = NewTask(3);
  for (int size : {64, 65, 96, 224}) {
    Image im;
    const Status s = task->Render(size, &im);
    ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(im.height, size);
    EXPECT_EQ(im.width, size);
    EXPECT_EQ(im.rgb.size(), static_cast<size_t>(size) * size * 3);
  }
  // Row 0 is the top: the grey-blue wall is at the top, the warm table at the bottom.
  Image im;
  ASSERT_TRUE(task->Render(64, &im).ok());
  EXPECT_LT(MeanChannel(im, 0, 4, 0), MeanChannel(im, 0, 4, 2));    // top: red < blue
  EXPECT_GT(MeanChannel(im, 56, 64, 0), MeanChannel(im, 56, 64, 2));  // bottom: red > blue

  EXPECT_EQ(task->Render(0, &im).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(task->Render(CubeModel::kMaxRenderSize + 1, &im).code(), StatusCode::kInvalidArgument);
}

TEST(CubeRender, RenderingDoesNotPerturbTheSimulation) {
  auto rendered = NewTask(4), plain = NewTask(4);
  const float action[5] = {0.5f, -0.3f, -0.8f, 0.2f, 1.0f};
  Image im;
  for (int t = 0; t < 10; ++t) {
    ASSERT_TRUE(rendered->Render(64, &im).ok());
    rendered->Step(action);
    plain->Step(action);
  }
  const TaskState a = rendered->GetState(), b = plain->GetState();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(CubeRender, ClonesRenderOnOtherThreads) {
  auto task = NewTask(5);
  Image here;
  ASSERT_TRUE(task->Render(64, &here).ok()) << task->Render(64, &here).ToString();
  std::unique_ptr<Task> clones[2] = {task->Clone(), task->Clone()};
  Image there[2];
  Status status[2];
  std::thread threads[2];
  for (int i = 0; i < 2; ++i)
    threads[i] = std::thread([&, i] {
      for (int k = 0; k < 3; ++k) status[i] = clones[i]->Render(64, &there[i]);
    });
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(status[i].ok()) << status[i].ToString();
    EXPECT_EQ(there[i].rgb, here.rgb);
  }
  // The original, whose context was current on this thread, still renders here; and a
  // clone that rendered elsewhere renders on this thread too.
  Image again;
  ASSERT_TRUE(task->Render(64, &again).ok());
  EXPECT_EQ(again.rgb, here.rgb);
  ASSERT_TRUE(clones[0]->Render(64, &again).ok());
  EXPECT_EQ(again.rgb, here.rgb);
}

}  // namespace
}  // namespace prism
