// The plan-call benchmark behind `prism bench plan` and bench/plan_benchmark.
//
// A "plan call" is what an episode does each time it replans: encode the current
// observation, run the prior head and the fusion (methods with a prior), and run
// J iterations of MPPI/CEM over the world model with K candidates. The goal is
// encoded once per episode and is not timed. One thread, no Eigen threading.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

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
};

// Returns a JSON object with ms_per_plan_median, ms_per_plan_p90, gflops,
// peak_gflops, flop_efficiency and the configuration that produced them.
StatusOr<nlohmann::json> RunPlanBench(const PlanBenchOptions& options);

}  // namespace prism
