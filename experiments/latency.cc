#include "experiments/latency.h"

#include <filesystem>

#include "common/perf/plan_bench.h"

namespace prism::experiments {

StatusOr<nlohmann::json> BenchPlanLatency(const std::string& models_root, const std::vector<std::string>& tasks, int calls) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& task : tasks) {
    const std::string dir = models_root + "/" + task;
    if (!std::filesystem::exists(dir + "/wm.safetensors") || !std::filesystem::exists(dir + "/prior.safetensors")) continue;
    PlanBenchOptions o;
    o.task_dims = task;
    o.models_dir = dir;
    o.method = Method::kPrismMppi;
    o.planner.samples = 128;
    o.calls = calls;
    PRISM_ASSIGN_OR_RETURN(nlohmann::json j, RunPlanBench(o));
    j["method"] = "prism_mppi";
    j["K"] = 128;
    out[task] = j;
  }
  return out;
}

}  // namespace prism::experiments
