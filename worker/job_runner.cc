#include "worker/job_runner.h"

#include <chrono>

#include "common/evaluation/evaluation.h"
#include "common/planning/method.h"

namespace prism::worker {

using nlohmann::json;

StatusOr<JobOutput> RunJob(const json& spec, EvalAssets& assets, int threads, const std::function<bool()>& interrupt) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* key : {"task", "method", "seed", "first_episode", "episodes", "planner"})
    if (!spec.contains(key)) return InvalidArgument(std::string("job spec lacks \"") + key + "\"");
  EvalOptions o;
  o.task = spec["task"].get<std::string>();
  PRISM_ASSIGN_OR_RETURN(o.method, ParseMethod(spec["method"].get<std::string>()));
  PRISM_RETURN_IF_ERROR(o.planner.ApplyJson(spec["planner"]));
  if (spec.contains("protocol") && !spec["protocol"].empty()) PRISM_RETURN_IF_ERROR(o.protocol.ApplyJson(spec["protocol"]));
  o.seed = spec["seed"].get<uint64_t>();
  o.threads = std::max(1, threads);
  o.progress = false;
  const int first = spec["first_episode"].get<int>(), count = spec["episodes"].get<int>();

  PRISM_ASSIGN_OR_RETURN(const EpisodeDataset* data, assets.EvalSet(o.task));
  ModelBundle models;
  if (!MethodIsOracle(o.method)) {
    const std::string dir = spec.contains("models") && spec["models"].is_string() ? spec["models"].get<std::string>() : "";
    PRISM_ASSIGN_OR_RETURN(models, assets.Models(o.task, dir, MethodUsesPrior(o.method)));
  }
  JobOutput out;
  for (int start = first; start < first + count; start += o.threads) {
    if (interrupt && interrupt()) return Status(StatusCode::kUnavailable, "interrupted");
    o.first_episode = start;
    o.episodes = std::min(o.threads, first + count - start);
    PRISM_ASSIGN_OR_RETURN(EvalResult r, RunEvaluation(o, *data, models));
    for (const EpisodeRecord& rec : r.records) out.records.push_back(rec.ToJson());
  }
  out.run = {{"eval_set", assets.Describe(*data)},
             {"protocol", o.protocol.ToJson()},
             {"threads", o.threads},
             {"git_commit", PRISM_GIT_COMMIT},
             {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  return out;
}

}  // namespace prism::worker
