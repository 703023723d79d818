// The plan-call latency the reports quote: `prism bench plan` (common/perf/plan_bench.h) on the
// models of each task, PRISM-MPPI at K = 128 with the paper's planner, one thread.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::experiments {

// task -> RunPlanBench JSON (+ "method", "K"), for each task whose <models_root>/<task>/wm.safetensors exists.
StatusOr<nlohmann::json> BenchPlanLatency(const std::string& models_root, const std::vector<std::string>& tasks, int calls = 30);

}  // namespace prism::experiments
