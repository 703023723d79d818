// The plan-call benchmark behind `prism bench plan` and bench/plan_benchmark.
//
// A "plan call" is what an episode does each time it replans: encode the current
// observation, run the prior head and the fusion (methods with a prior), and run
// J iterations of MPPI/CEM over the world model with K candidates. For method dp
// it is one action-chunk call: encode the observation and run the diffusion
// policy's ddim_steps denoising steps (<models>/dp.safetensors, or a random policy
// at the default sizes); K, J and FLOP efficiency do not apply and are not reported.
// The goal is encoded once per episode and is not timed. One thread, no Eigen threading.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "common/nn/small_gemm.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "common/util/status.h"

namespace prism {

struct PlanBenchOptions {
  std::string task_dims = "pusht";  // default model sizes of "pusht" (A = 2) or "cube" (A = 5)
  std::string models_dir;           // if set: load <dir>/wm.safetensors and <dir>/prior.safetensors
  nlohmann::json wm_overrides = nlohmann::json::object();  // fields of WorldModelConfig to change (random models only)
  Method method = Method::kPrismMppi;
  PlannerConfig planner;            // samples = K
  int calls = 30;                   // timed plan calls
  int warmup = 3;
  uint64_t seed = 0;
  bool measure_peak = true;
  GemmBackend gemm = GemmBackend::kXsmm;  // the rollout GEMMs' library (small_gemm.h); set process-wide
};

// Returns a JSON object with ms_per_plan_median, ms_per_plan_p90, gflops,
// peak_gflops, flop_efficiency and the configuration that produced them (with gemm_backend and the
// precision that ran: bf16 falls back to fp32 on CPUs without AVX512-BF16).
StatusOr<nlohmann::json> RunPlanBench(const PlanBenchOptions& options);

// One seeded plan call (the first of RunPlanBench's sequence: the same images, models and key),
// recorded for checking another implementation against ours (bench/torch/plan_call.py --check).
// Writes a safetensors file (format "prism-plan-trace-v1"; metadata "trace" holds method, K, J,
// the planner and world-model configs and the key) with F32 tensors:
//   obs, goal_image   (P, P, 3)   the images, 0..255
//   history, goal     (h*D), (D)  our embeddings of them (the history repeats z_t)
//   init_mean/_std    (N)         the initial distribution, N = H*B*A
//   candidates        (J, K, N)   per iteration, candidate 0 the current mean
//   costs             (J, K)      per iteration
//   plan              (N)         the returned plan
Status WritePlanTrace(const PlanBenchOptions& options, const std::string& out_path);

}  // namespace prism
