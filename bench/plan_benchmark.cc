// Google Benchmark over the same plan-call loop as `prism bench plan`:
// encode + prior + fusion + J iterations of the planner, default model sizes, one thread;
// beside it, the calls of the planner-free methods at the same sizes: the prior head alone (bc) and a
// diffusion-policy action chunk (dp: encode + 10 DDIM steps of the default UNet1D), per task.
#include <benchmark/benchmark.h>

#include "common/nn/diffusion_policy.h"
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

void BM_PriorHead(benchmark::State& state, const char* task) {
  WorldModelConfig wc = *WorldModelConfig::ForTask(task);
  PriorHeadConfig hc;
  hc.embed_dim = wc.embed_dim;
  hc.action_dim = wc.action_dim;
  PriorHead prior = *PriorHead::Random(hc, 2);
  PriorWorkspace ws;
  DiagonalGaussian out;
  const Eigen::VectorXf z = Eigen::VectorXf::Ones(wc.embed_dim), goal = Eigen::VectorXf::Zero(wc.embed_dim);
  for (auto _ : state) {
    prior.Forward(z, goal, &ws, &out);
    benchmark::DoNotOptimize(out.mean.data());
  }
}

void BM_DpChunk(benchmark::State& state, const char* task) {
  WorldModelConfig wc = *WorldModelConfig::ForTask(task);
  WorldModel wm = *WorldModel::Random(wc, 1);
  DiffusionPolicyConfig dc;
  dc.embed_dim = wc.embed_dim;
  dc.unet.cond_dim = 2 * wc.embed_dim;
  dc.unet.action_dim = wc.action_dim;
  ActionRange range{Eigen::VectorXf::Constant(wc.action_dim, -1.0f), Eigen::VectorXf::Ones(wc.action_dim)};
  DiffusionPolicy dp = *DiffusionPolicy::Random(dc, range, 3);
  Image obs(wc.image_size, wc.image_size);
  for (size_t i = 0; i < obs.rgb.size(); ++i) obs.rgb[i] = static_cast<uint8_t>(CounterBits(5, i));
  EncoderWorkspace ws;
  Eigen::VectorXf z;
  const Eigen::VectorXf goal = Eigen::VectorXf::Ones(wc.embed_dim);
  Eigen::MatrixXf chunk;
  uint64_t call = 0;
  for (auto _ : state) {
    (void)wm.Encode(obs, &ws, &z);
    (void)dp.Act(z, goal, DeriveKey({0, call++}), &chunk);
    benchmark::DoNotOptimize(chunk.data());
  }
  state.counters["params"] = static_cast<double>(dp.num_params());
}

BENCHMARK_CAPTURE(BM_PriorHead, pusht, "pusht")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PriorHead, cube, "cube")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DpChunk, pusht, "pusht")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DpChunk, cube, "cube")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCall, pusht_prism_mppi, "pusht", Method::kPrismMppi)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCall, pusht_mppi, "pusht", Method::kMppi)->Arg(128)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanCall, cube_prism_mppi, "cube", Method::kPrismMppi)->Arg(32)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace prism

BENCHMARK_MAIN();
