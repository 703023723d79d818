// prism bench plan: time plan calls (see common/perf/plan_bench.h).
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/perf/plan_bench.h"

namespace prism::cli {
namespace {

int g_exit_code = 0;

struct BenchOptions {
  std::string task_dims = "pusht";
  std::string models;
  std::string method = "prism_mppi";
  int k = 128;
  int calls = 30;
  int warmup = 3;
  std::string planner_json;
  std::string wm_json;
  bool json = false;
  bool no_peak = false;
  std::string gemm = "xsmm";
  uint64_t seed = 0;
  std::string out;
};

// Builds the benchmark's options from the flags; prints the error and returns false on bad input.
bool MakePlanBenchOptions(const BenchOptions& o, const std::string& cmd, PlanBenchOptions* out) {
  PlanBenchOptions& b = *out;
  auto method = ParseMethod(o.method);
  if (!method.ok()) { std::cerr << cmd << ": " << method.status().message() << "\n"; return false; }
  if (MethodIsOracle(*method) || (*method == Method::kDp && cmd == "prism bench trace")) {
    std::cerr << cmd << ": " << MethodName(*method) << " does not plan over a world model; use a world-model method\n";
    return false;
  }
  b.method = *method;
  b.seed = o.seed;
  b.task_dims = o.task_dims;
  b.models_dir = o.models;
  b.calls = o.calls;
  b.warmup = o.warmup;
  b.measure_peak = !o.no_peak;
  if (!ParseGemmBackend(o.gemm, &b.gemm)) {
    std::cerr << cmd << ": --gemm must be xsmm or eigen, got '" << o.gemm << "'\n";
    return false;
  }
  if (Status s = ApplyPlannerFlag(o.planner_json, &b.planner); !s.ok()) {
    std::cerr << cmd << ": " << s.message() << "\n";
    return false;
  }
  if (!o.wm_json.empty()) {
    b.wm_overrides = nlohmann::json::parse(o.wm_json, nullptr, false);
    if (b.wm_overrides.is_discarded() || !b.wm_overrides.is_object()) {
      std::cerr << cmd << ": --wm-config must be a JSON object\n";
      return false;
    }
    if (!o.models.empty()) { std::cerr << cmd << ": --wm-config applies to random models, not --models\n"; return false; }
  }
  b.planner.samples = o.k;
  return true;
}

int RunBenchPlan(const BenchOptions& o) {
  PlanBenchOptions b;
  if (!MakePlanBenchOptions(o, "prism bench plan", &b)) return 2;
  auto r = RunPlanBench(b);
  if (!r.ok()) { std::cerr << "prism bench plan: " << r.status().ToString() << "\n"; return 1; }
  const nlohmann::json& j = *r;
  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s %s K=%d J=%d H=%d (%s, %s): median %.2f ms, p90 %.2f ms per plan call (encode %.3f ms, prior+fusion %.3f ms)\n",
                j["task_dims"].get<std::string>().c_str(), o.method.c_str(), o.k, j["J"].get<int>(),
                j["H"].get<int>(), j["gemm_backend"].get<std::string>().c_str(), j["precision"].get<std::string>().c_str(),
                j["ms_per_plan_median"].get<double>(), j["ms_per_plan_p90"].get<double>(),
                j["ms_encode_median"].get<double>(), j["ms_prior_and_fusion_median"].get<double>());
    std::printf("%.1f GFLOP/s of a %.1f GFLOP/s FMA peak: efficiency %.2f\n", j["gflops"].get<double>(),
                j["peak_gflops"].get<double>(), j["flop_efficiency"].get<double>());
  }
  return 0;
}

int RunBenchTrace(const BenchOptions& o) {
  PlanBenchOptions b;
  if (!MakePlanBenchOptions(o, "prism bench trace", &b)) return 2;
  if (Status s = WritePlanTrace(b, o.out); !s.ok()) {
    std::cerr << "prism bench trace: " << s.ToString() << "\n";
    return 1;
  }
  if (o.json) std::cout << nlohmann::json({{"trace", o.out}}).dump() << "\n";
  else std::cout << "wrote " << o.out << "\n";
  return 0;
}

// The flags `plan` and `trace` share.
void AddModelFlags(CLI::App* cmd, BenchOptions* o) {
  cmd->add_option("--task-dims", o->task_dims, "default model sizes of this task")->check(CLI::IsMember({"pusht", "cube"}));
  cmd->add_option("--models", o->models, "directory with wm.safetensors and prior.safetensors (default: random models)");
  cmd->add_option("--method", o->method, "bc, mppi, mppi_warm, prism_mppi, prism_cem, cem; for plan also dp (one action-chunk call)");
  cmd->add_option("--K", o->k, "candidates per iteration")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--planner", o->planner_json, "planner overrides as JSON, e.g. '{\"iterations\": 10}'");
  cmd->add_option("--wm-config", o->wm_json,
                  "world-model size overrides for the random models as JSON, e.g. '{\"predictor_hidden\": 192}'");
  cmd->add_option("--gemm", o->gemm, "the rollout GEMMs' library: xsmm (default) or eigen (the reference)")
      ->check(CLI::IsMember({"xsmm", "eigen"}));
  cmd->add_option("--seed", o->seed, "seeds the images, the random models and the plan keys");
  cmd->add_flag("--json", o->json, "print JSON");
}

}  // namespace

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

void RegisterBench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks");
  bench->require_subcommand(1);
  auto o = std::make_shared<BenchOptions>();
  CLI::App* plan = bench->add_subcommand("plan", "Time plan calls of one method (one thread) and report FLOP efficiency");
  AddModelFlags(plan, o.get());
  plan->add_option("--calls", o->calls, "timed plan calls")->check(CLI::Range(1, 100000));
  plan->add_option("--warmup", o->warmup, "untimed plan calls first")->check(CLI::Range(0, 100000));
  plan->add_flag("--no-peak", o->no_peak, "skip the FMA peak probe");
  plan->callback([o] { SetExitCode(RunBenchPlan(*o)); });
  CLI::App* trace = bench->add_subcommand(
      "trace", "Record one seeded plan call (images, embeddings, every iteration's candidates and costs, the plan) "
               "as safetensors, to check another implementation against (bench/torch/plan_call.py --check)");
  AddModelFlags(trace, o.get());
  trace->add_option("--out", o->out, "the trace file (.safetensors)")->required();
  trace->callback([o] { SetExitCode(RunBenchTrace(*o)); });
}

}  // namespace prism::cli
