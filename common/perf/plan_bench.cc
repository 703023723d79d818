#include "common/perf/plan_bench.h"

#include <algorithm>
#include <optional>
#include <chrono>
#include <vector>

#include "common/latent/latent_planner.h"
#include "common/nn/diffusion_policy.h"
#include "common/nn/model_bundle.h"
#include "common/nn/prior_head.h"
#include "common/nn/safetensors.h"
#include "common/nn/world_model.h"
#include "common/perf/flops_probe.h"
#include "common/util/build_commit.h"
#include "common/util/random.h"

namespace prism {
namespace {

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

Image RandomImage(int size, uint64_t key) {
  Image img(size, size);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<uint8_t>(CounterBits(key, i) >> 56);
  return img;
}

struct BenchModels {
  std::optional<WorldModel> wm;
  std::optional<PriorHead> prior;
  std::optional<DiffusionPolicy> dp;  // method dp only
};

// The models of a benchmark: loaded from options.models_dir, or random at the task's default sizes.
StatusOr<BenchModels> MakeBenchModels(const PlanBenchOptions& o) {
  BenchModels m;
  if (!o.models_dir.empty()) {
    PRISM_ASSIGN_OR_RETURN(m.wm, WorldModel::Load(o.models_dir + "/wm.safetensors"));
    if (MethodUsesPrior(o.method)) { PRISM_ASSIGN_OR_RETURN(m.prior, PriorHead::Load(o.models_dir + "/prior.safetensors")); }
    if (o.method == Method::kDp) {
      // Through the bundle, so a dp file trained on another world model is refused as in an episode.
      PRISM_ASSIGN_OR_RETURN(ModelBundle bundle, ModelBundle::Load(o.models_dir, false, true));
      m.dp = *bundle.dp;
    }
    return m;
  }
  PRISM_ASSIGN_OR_RETURN(WorldModelConfig base, WorldModelConfig::ForTask(o.task_dims));
  base.action_block = o.planner.action_block;
  nlohmann::json merged = base.ToJson();
  merged.merge_patch(o.wm_overrides);
  PRISM_ASSIGN_OR_RETURN(WorldModelConfig wc, WorldModelConfig::FromJson(merged));
  PRISM_ASSIGN_OR_RETURN(m.wm, WorldModel::Random(wc, o.seed));
  PriorHeadConfig pc;
  pc.embed_dim = wc.embed_dim;
  pc.horizon = o.planner.horizon;
  pc.action_block = wc.action_block;
  pc.action_dim = wc.action_dim;
  PRISM_ASSIGN_OR_RETURN(m.prior, PriorHead::Random(pc, o.seed + 1));
  if (o.method == Method::kDp) {
    DiffusionPolicyConfig dc;  // the shipped default sizes (diffusion_policy.h)
    dc.embed_dim = wc.embed_dim;
    dc.unet.action_dim = wc.action_dim;
    dc.unet.cond_dim = 2 * wc.embed_dim;
    ActionRange range{-Eigen::VectorXf::Ones(wc.action_dim), Eigen::VectorXf::Ones(wc.action_dim)};
    PRISM_ASSIGN_OR_RETURN(m.dp, DiffusionPolicy::Random(dc, range, o.seed + 2));
  }
  return m;
}

// Per-call timings of one benchmark run.
struct CallTimes {
  std::vector<double> total_ms, encode_ms, extra_ms;  // extra: what the call reports (prior + fusion for planners)
};

// The timing loop every method shares: o.warmup untimed calls, then o.calls timed ones, each on a fresh seeded random
// observation encoded inside the timed span (as in an episode) and the same goal. `call(z, z_goal, key, &extra_ms)`
// runs the method's part of the call.
template <typename Call>
StatusOr<CallTimes> TimeCalls(const PlanBenchOptions& o, const WorldModel& wm, Call&& call) {
  const WorldModelConfig& wc = wm.config();
  EncoderWorkspace enc_ws;
  Eigen::VectorXf z, z_goal;
  PRISM_RETURN_IF_ERROR(wm.Encode(RandomImage(wc.image_size, DeriveKey({o.seed, 99})), &enc_ws, &z_goal));
  CallTimes t;
  for (int c = 0; c < o.warmup + o.calls; ++c) {
    const Image obs = RandomImage(wc.image_size, DeriveKey({o.seed, static_cast<uint64_t>(c)}));
    const auto t0 = std::chrono::steady_clock::now();
    PRISM_RETURN_IF_ERROR(wm.Encode(obs, &enc_ws, &z));
    const auto t1 = std::chrono::steady_clock::now();
    double extra_ms = 0.0;
    PRISM_RETURN_IF_ERROR(call(z, z_goal, DeriveKey({o.seed, 7, static_cast<uint64_t>(c)}), &extra_ms));
    const auto t2 = std::chrono::steady_clock::now();
    if (c < o.warmup) continue;
    t.total_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
    t.encode_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    t.extra_ms.push_back(extra_ms);
  }
  return t;
}

// The fields every method's result carries.
nlohmann::json CommonFields(const PlanBenchOptions& o, const WorldModel& wm, const CallTimes& t) {
  nlohmann::json j;
  j["task_dims"] = o.models_dir.empty() ? o.task_dims : "models:" + o.models_dir;
  j["method"] = MethodName(o.method);
  j["A"] = wm.config().action_dim;
  j["threads"] = 1;
  j["calls"] = o.calls;
  j["ms_per_plan_median"] = Percentile(t.total_ms, 0.5);
  j["ms_per_plan_p90"] = Percentile(t.total_ms, 0.9);
  j["ms_per_plan_min"] = *std::min_element(t.total_ms.begin(), t.total_ms.end());
  j["ms_encode_median"] = Percentile(t.encode_ms, 0.5);
  j["world_model_params"] = wm.num_params();
  j["world_model_config"] = wm.config().ToJson();
  j["git_commit"] = prism::BuildCommit();
  return j;
}

// Method dp: a "plan call" is one action-chunk call, encode + ddim_steps denoising steps of the UNet.
StatusOr<nlohmann::json> RunDpBench(const PlanBenchOptions& o, BenchModels& models) {
  const WorldModel& wm = *models.wm;
  const DiffusionPolicy& dp = *models.dp;
  Eigen::MatrixXf actions;
  PRISM_ASSIGN_OR_RETURN(CallTimes t, TimeCalls(o, wm, [&](const Eigen::VectorXf& z, const Eigen::VectorXf& z_goal,
                                                           uint64_t key, double*) { return dp.Act(z, z_goal, key, &actions); }));
  const DiffusionPolicyConfig& dc = dp.config();
  nlohmann::json j = CommonFields(o, wm, t);  // ms_per_plan_*: per action-chunk call
  j["ddim_steps"] = dc.ddim_steps;
  j["execute"] = dc.execute;
  j["ms_per_denoising_step_median"] = (Percentile(t.total_ms, 0.5) - Percentile(t.encode_ms, 0.5)) / dc.ddim_steps;
  j["dp_params"] = dp.num_params();
  j["dp_config"] = dc.ToJson();
  return j;
}

}  // namespace

StatusOr<nlohmann::json> RunPlanBench(const PlanBenchOptions& o) {
  if (o.calls < 1) return InvalidArgument("bench: --calls must be >= 1");
  if (MethodIsOracle(o.method)) return InvalidArgument("bench: the oracles plan on the simulator, not a world model");
  PRISM_ASSIGN_OR_RETURN(BenchModels models, MakeBenchModels(o));
  if (o.method == Method::kDp) return RunDpBench(o, models);
  std::optional<WorldModel>& wm = models.wm;
  std::optional<PriorHead>& prior = models.prior;
  SetGemmBackend(o.gemm);
  PRISM_ASSIGN_OR_RETURN(auto planner, LatentPlanner::Create(o.method, o.planner, &*wm, prior ? &*prior : nullptr));

  const WorldModelConfig& wc = wm->config();
  const int d = wc.embed_dim;
  Eigen::VectorXf history(static_cast<Eigen::Index>(wc.history) * d), plan;
  PRISM_ASSIGN_OR_RETURN(CallTimes t, TimeCalls(o, *wm, [&](const Eigen::VectorXf& z, const Eigen::VectorXf& z_goal,
                                                            uint64_t key, double* prior_ms) {
    for (int h = 0; h < wc.history; ++h) history.segment(static_cast<Eigen::Index>(h) * d, d) = z;
    PlanCallStats stats;
    Status st = planner->Plan(history, z_goal, key, &plan, &stats);
    *prior_ms = stats.prior_ms;
    return st;
  }));

  const PlannerConfig& pc = o.planner;
  int64_t flops = wm->EncodeFlops();
  if (MethodUsesPrior(o.method)) flops += prior->Flops();
  if (o.method != Method::kBc) flops += static_cast<int64_t>(pc.iterations) * wm->RolloutFlops(pc.samples, pc.horizon);
  const double median = Percentile(t.total_ms, 0.5);
  const double gflops = static_cast<double>(flops) / (median * 1e-3) / 1e9;
  const double peak = o.measure_peak ? MeasurePeakGflops() : 0.0;

  nlohmann::json j = CommonFields(o, *wm, t);
  j["K"] = pc.samples;
  j["J"] = pc.iterations;
  j["H"] = pc.horizon;
  j["B"] = pc.action_block;
  j["gemm_backend"] = GemmBackendName(o.gemm);
  j["precision_requested"] = PrecisionName(pc.precision);
  j["precision"] = PrecisionName(wm->RolloutPrecision(pc.precision));
  j["ms_prior_and_fusion_median"] = Percentile(t.extra_ms, 0.5);
  j["flops_per_plan"] = flops;
  j["gflops"] = gflops;
  j["peak_gflops"] = peak;
  j["flop_efficiency"] = peak > 0 ? gflops / peak : 0.0;
  j["prior_params"] = prior ? prior->num_params() : 0;
  return j;
}

Status WritePlanTrace(const PlanBenchOptions& o, const std::string& out_path) {
  if (o.method == Method::kBc || o.method == Method::kDp || MethodIsOracle(o.method))
    return InvalidArgument("bench trace: " + std::string(MethodName(o.method)) + " makes no plan iterations over a world model to trace");
  PRISM_ASSIGN_OR_RETURN(BenchModels models, MakeBenchModels(o));
  const WorldModel& wm = *models.wm;
  SetGemmBackend(o.gemm);
  PRISM_ASSIGN_OR_RETURN(auto planner,
                         LatentPlanner::Create(o.method, o.planner, &wm, models.prior ? &*models.prior : nullptr));
  const WorldModelConfig& wc = wm.config();
  const int d = wc.embed_dim;
  EncoderWorkspace enc_ws;
  Eigen::VectorXf z, z_goal, plan, history(static_cast<Eigen::Index>(wc.history) * d);
  const Image goal_image = RandomImage(wc.image_size, DeriveKey({o.seed, 99}));
  const Image obs = RandomImage(wc.image_size, DeriveKey({o.seed, 0}));
  PRISM_RETURN_IF_ERROR(wm.Encode(goal_image, &enc_ws, &z_goal));
  PRISM_RETURN_IF_ERROR(wm.Encode(obs, &enc_ws, &z));
  for (int h = 0; h < wc.history; ++h) history.segment(static_cast<Eigen::Index>(h) * d, d) = z;
  const uint64_t key = DeriveKey({o.seed, 7, 0});
  PlanTrace trace;
  PRISM_RETURN_IF_ERROR(planner->Plan(history, z_goal, key, &plan, nullptr, nullptr, &trace));

  const int64_t j = static_cast<int64_t>(trace.costs.size()), k = o.planner.samples, n = plan.size();
  std::vector<float> obs_f(obs.rgb.begin(), obs.rgb.end()), goal_f(goal_image.rgb.begin(), goal_image.rgb.end());
  std::vector<float> cands, costs;
  cands.reserve(static_cast<size_t>(j * k * n));
  costs.reserve(static_cast<size_t>(j * k));
  for (int64_t i = 0; i < j; ++i) {
    cands.insert(cands.end(), trace.candidates[i].data(), trace.candidates[i].data() + k * n);  // column-major (N, K)
    costs.insert(costs.end(), trace.costs[i].data(), trace.costs[i].data() + k);
  }
  const int64_t p = wc.image_size;
  const std::vector<TensorToWrite> tensors = {
      {"obs", {p, p, 3}, obs_f.data()},
      {"goal_image", {p, p, 3}, goal_f.data()},
      {"history", {history.size()}, history.data()},
      {"goal", {z_goal.size()}, z_goal.data()},
      {"init_mean", {n}, trace.init.mean.data()},
      {"init_std", {n}, trace.init.stddev.data()},
      {"candidates", {j, k, n}, cands.data()},
      {"costs", {j, k}, costs.data()},
      {"plan", {n}, plan.data()},
  };
  nlohmann::json meta = {{"method", MethodName(o.method)},
                         {"K", k},
                         {"J", j},
                         {"key", std::to_string(key)},
                         {"gemm_backend", GemmBackendName(o.gemm)},
                         {"precision", PrecisionName(wm.RolloutPrecision(o.planner.precision))},
                         {"planner", o.planner.ToJson()},
                         {"world_model_config", wc.ToJson()},
                         {"models", o.models_dir}};
  return WriteSafetensors(out_path, tensors, {{"format", "prism-plan-trace-v1"}, {"trace", meta.dump()}});
}

}  // namespace prism
