// Google Benchmark over the same plan-call loop as `prism bench plan`:
// encode + prior + fusion + J iterations of the planner, default model sizes, one thread.
#include <benchmark/benchmark.h>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/latent/latent_planner.h"
#include "common/util/random.h"

namespace prism {
namespace {

void BM_PlanCall(benchmark::State& state, const char* task, Method method) {
  PlannerConfig pc;
  pc.samples = static_cast<int>(state.range(0));
  WorldModelConfig wc = *WorldModelConfig::ForTask(task);
  WorldModel wm = *WorldModel::Random(wc, 1);
  PriorHeadConfig hc;
  hc.embed_dim = wc.embed_dim;
  hc.action_dim = wc.action_dim;
  PriorHead prior = *PriorHead::Random(hc, 2);
  auto planner = std::move(LatentPlanner::Create(method, pc, &wm, &prior).value());
  Image obs(wc.image_size, wc.image_size);
  for (size_t i = 0; i < obs.rgb.size(); ++i) obs.rgb[i] = static_cast<uint8_t>(CounterBits(5, i));
  EncoderWorkspace ws;
  Eigen::VectorXf z, goal = Eigen::VectorXf::Ones(wc.embed_dim), plan;
  uint64_t call = 0;
  for (auto _ : state) {
    (void)wm.Encode(obs, &ws, &z);
    const Eigen::VectorXf history = z.replicate(wc.history, 1);
    (void)planner->Plan(history, goal, DeriveKey({0, call++}), &plan);
    benchmark::DoNotOptimize(plan.data());
  }
  const int64_t flops = wm.EncodeFlops() + prior.Flops() + int64_t{pc.iterations} * wm.RolloutFlops(pc.samples, pc.horizon);
  state.counters["GFLOPs"] = benchmark::Counter(static_cast<double>(flops) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK_CAPTURE(BM_PlanCall, pusht_prism_mppi, "pusht", Method::kPrismMppi)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCall, pusht_mppi, "pusht", Method::kMppi)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCall, cube_prism_mppi, "cube", Method::kPrismMppi)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace prism

BENCHMARK_MAIN();
