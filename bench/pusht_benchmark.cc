// Google Benchmark for the PushT simulator: env steps per second (free motion
// mixed with pushing, and pushing only), milliseconds per rendered frame, and
// the expert's success rate and time per episode on seeds 0..199.
//
//   pusht_benchmark                                  # everything
//   pusht_benchmark --benchmark_filter=Expert        # the expert's 200 episodes only
#include <benchmark/benchmark.h>

#include <chrono>

#include "common/tasks/pusht/pusht_expert.h"
#include "common/tasks/pusht/pusht_task.h"
#include "common/util/random.h"

namespace prism {
namespace {

// Random actions from random starts; a new episode every 100 steps. Most steps
// have the agent away from the block (the cheap path), some push it.
void BM_StepRandom(benchmark::State& state) {
  PushTTask task;
  uint64_t t = 0, episode = 0;
  task.Reset(episode);
  for (auto _ : state) {
    float u[2];
    FillUniform(DeriveKey({1, t}), u, 2);
    const float a[2] = {2 * u[0] - 1, 2 * u[1] - 1};
    task.Step(a);
    if (++t % 100 == 0) task.Reset(++episode);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StepRandom);

// Every step pushes the block (a full Box2D world per step).
void BM_StepPushing(benchmark::State& state) {
  PushTTask task;
  const TaskState start = {256, 256 - pusht::kAgentRadius - 2, 256 + 10, 256, 0.2, 0, 0};
  (void)task.SetState(start);
  const float push[2] = {0.05f, 0.3f};
  int t = 0;
  for (auto _ : state) {
    task.Step(push);
    if (++t % 20 == 0) (void)task.SetState(start);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_StepPushing);

void BM_Render(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  PushTTask task;
  task.Reset(3);
  Image img;
  for (auto _ : state) {
    (void)task.Render(size, &img);
    benchmark::DoNotOptimize(img.rgb.data());
  }
}
BENCHMARK(BM_Render)->Arg(64)->Arg(96)->Arg(224)->Unit(benchmark::kMillisecond);

// The expert from Reset(seed), seeds 0..199, at most 300 steps each.
void BM_ExpertEpisodes(benchmark::State& state) {
  constexpr int kEpisodes = 200, kMaxSteps = 300;
  int successes = 0;
  int64_t steps = 0;
  for (auto _ : state) {
    successes = 0;
    steps = 0;
    for (uint64_t seed = 0; seed < kEpisodes; ++seed) {
      PushTTask task;
      task.Reset(seed);
      PushTExpert expert(ExpertOptions{});
      expert.Begin(task, seed);
      float a[2];
      for (int t = 0; t < kMaxSteps && expert.Act(task, a); ++t, ++steps) task.Step(a);
      successes += expert.Succeeded(task);
    }
  }
  state.counters["success_rate"] = static_cast<double>(successes) / kEpisodes;
  state.counters["mean_steps"] = static_cast<double>(steps) / kEpisodes;
  state.counters["episodes"] = benchmark::Counter(kEpisodes, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ExpertEpisodes)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace prism

BENCHMARK_MAIN();
