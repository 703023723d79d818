#include "worker/job_runner.h"

#include <chrono>

#include "common/contract/job_spec.h"
#include "common/evaluation/evaluation.h"
#include "common/planning/method.h"
#include "common/util/build_commit.h"

namespace prism::worker {

using nlohmann::json;

StatusOr<JobOutput> RunJob(const json& payload, EvalAssets& assets, int threads, const std::function<bool()>& interrupt) {
  const auto t0 = std::chrono::steady_clock::now();
  PRISM_ASSIGN_OR_RETURN(const contract::JobSpec spec, contract::JobSpec::FromJson(payload));
  EvalOptions o;
  o.task = spec.task;
  o.method = spec.method;
  o.planner = spec.planner;
  o.protocol = spec.protocol;
  o.seed = static_cast<uint64_t>(spec.seed);
  o.threads = std::max(1, threads);
  o.progress = false;
  const int first = spec.first_episode, count = spec.episodes;

  PRISM_ASSIGN_OR_RETURN(const EpisodeDataset* data, assets.PairSet(o.task, o.protocol.pairs));
  ModelBundle models;
  json models_used = nullptr;
  if (!MethodIsOracle(o.method)) {
    const contract::ModelRef ref = spec.models.value_or(contract::ModelRef{spec.task, std::nullopt});
    PRISM_ASSIGN_OR_RETURN(LoadedModels loaded, assets.Models(ref, o.method));
    models = loaded.bundle;
    models_used = loaded.ToJson();
  }
  JobOutput out;
  if (interrupt && interrupt()) return Status(StatusCode::kUnavailable, "interrupted");
  o.first_episode = first;
  o.episodes = count;
  o.interrupt = interrupt;
  PRISM_ASSIGN_OR_RETURN(EvalResult r, RunEvaluation(o, *data, models));  // kUnavailable "interrupted" if stopped
  for (const EpisodeRecord& rec : r.records) out.records.push_back(rec.ToJson());
  out.run = {{"eval_set", assets.Describe(*data)},  // the pair set (the training set under protocol pairs "train")
             {"protocol", o.protocol.ToJson()},
             {"threads", o.threads},
             {"models", models_used},
             {"git_commit", prism::BuildCommit()},
             {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  return out;
}

}  // namespace prism::worker
