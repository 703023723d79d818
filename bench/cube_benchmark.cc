// Cube task benchmarks: env steps per second, ms per rendered frame, and the expert's
// success rate and time per episode.
//   cube_benchmark --benchmark_filter='Step|Render'   simulator and renderer only
//   cube_benchmark --benchmark_filter=Expert          200 episodes (seeds 0..199, ~1 min)
#include <benchmark/benchmark.h>

#include <vector>

#include "common/tasks/cube/cube_expert.h"
#include "common/tasks/cube/cube_task.h"
#include "common/util/random.h"

namespace prism {
namespace {

std::unique_ptr<CubeTask> NewTaskOrSkip(benchmark::State& state) {
  auto task = CubeTask::Create();
  if (!task.ok()) {
    state.SkipWithError(task.status().ToString().c_str());
    return nullptr;
  }
  return std::move(task).value();
}

// One env step (IK + 25 physics steps) under random actions, gripper toggling.
void BM_CubeStep(benchmark::State& state) {
  auto task = NewTaskOrSkip(state);
  if (!task) return;
  constexpr int kEpisode = 200;
  std::vector<float> actions(kEpisode * 5);
  FillUniform(DeriveKey({42}), actions.data(), actions.size());
  for (size_t i = 0; i < actions.size(); ++i) actions[i] = 2.0f * actions[i] - 1.0f;
  task->Reset(0);
  int t = 0;
  for (auto _ : state) {
    task->Step(actions.data() + 5 * t);
    if (++t == kEpisode) {
      t = 0;
      task->Reset(static_cast<uint64_t>(state.iterations()));
    }
  }
  state.SetItemsProcessed(state.iterations());  // items_per_second = env steps per second
}
BENCHMARK(BM_CubeStep)->Unit(benchmark::kMicrosecond);

// One frame of the given size (scene update, draw, read back, flip).
void BM_CubeRender(benchmark::State& state) {
  auto task = NewTaskOrSkip(state);
  if (!task) return;
  task->Reset(1);
  const int size = static_cast<int>(state.range(0));
  Image image;
  if (Status s = task->Render(size, &image); !s.ok()) {  // context creation, outside the timing
    state.SkipWithError(s.ToString().c_str());
    return;
  }
  for (auto _ : state) {
    if (Status s = task->Render(size, &image); !s.ok()) {
      state.SkipWithError(s.ToString().c_str());
      return;
    }
    benchmark::DoNotOptimize(image.rgb.data());
  }
}
// Wall time: Mesa's llvmpipe rasterises on its own threads, invisible to CPU time.
BENCHMARK(BM_CubeRender)->Arg(64)->Arg(96)->Arg(224)->Unit(benchmark::kMillisecond)->UseRealTime();

// The reference data protocol: 200 episodes of 200 steps (seeds 0..199), action noise
// 0.1, no rendering; success is judged after the last step.
void BM_CubeExpert200Episodes(benchmark::State& state) {
  auto task = NewTaskOrSkip(state);
  if (!task) return;
  constexpr int kEpisodes = 200, kSteps = 200;
  CubeExpert expert(ExpertOptions{.action_noise = 0.1});
  int successes = 0;
  double finished_steps = 0.0;
  for (auto _ : state) {
    successes = 0;
    finished_steps = 0.0;
    for (uint64_t seed = 0; seed < kEpisodes; ++seed) {
      task->Reset(seed);
      expert.Begin(*task, seed);
      float a[5];
      int done_at = kSteps;
      for (int t = 0; t < kSteps; ++t) {
        if (!expert.Act(*task, a) && done_at == kSteps) done_at = t;
        task->Step(a);
      }
      successes += expert.Succeeded(*task);
      finished_steps += done_at;
    }
  }
  state.counters["success_rate"] = static_cast<double>(successes) / kEpisodes;
  state.counters["expert_done_step"] = finished_steps / kEpisodes;  // mean step at which Act returned false
  // Time per episode = the reported time / 200.
  state.counters["episodes"] = kEpisodes;
}
BENCHMARK(BM_CubeExpert200Episodes)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace prism

BENCHMARK_MAIN();
