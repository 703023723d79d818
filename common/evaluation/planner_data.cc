#include "common/evaluation/planner_data.h"

#include <chrono>
#include <mutex>

#include "common/util/build_commit.h"
#include "common/util/progress.h"
#include "common/util/random.h"
#include "common/util/thread_pool.h"

namespace prism {

StatusOr<PlannerDataSummary> CollectPlannerData(const PlannerDataOptions& po, const EpisodeDataset& source,
                                                const ModelBundle& models) {
  const EvalOptions& o = po.eval;
  PRISM_RETURN_IF_ERROR(o.planner.Validate());
  if (o.episodes < 1) return InvalidArgument("planner data: episodes must be >= 1");
  if (po.out.empty()) return InvalidArgument("planner data: --out is required");
  if (!source.task().empty() && source.task() != o.task)
    return InvalidArgument("source set '" + source.path() + "' was collected for task '" + source.task() + "', not '" + o.task + "'");
  PRISM_ASSIGN_OR_RETURN(std::vector<StartGoal> pairs, ChooseStartGoals(source, o.protocol, o.seed, o.episodes));
  PRISM_ASSIGN_OR_RETURN(ActionScaler scaler, ActionScaler::Fit(source.actions()));
  const int threads = std::max(1, std::min(o.threads, o.episodes));
  PRISM_ASSIGN_OR_RETURN(EpisodeWorkers workers, MakeEpisodeWorkers(o, threads, models, scaler));
  auto& tasks = workers.tasks;
  auto& policies = workers.policies;
  const nlohmann::json task_options = tasks[0]->options();
  tasks[0]->Reset(0);
  PRISM_ASSIGN_OR_RETURN(auto writer, EpisodeWriter::Create(po.out, source.image_size(), tasks[0]->action_dim(),
                                                            static_cast<int>(tasks[0]->ObservationState().size()),
                                                            static_cast<int>(tasks[0]->GetState().size())));
  const auto t0 = std::chrono::steady_clock::now();
  ProgressBar bar("planner data " + o.task + " " + std::string(MethodName(o.method)), o.episodes, o.progress);
  int successes = 0, done = 0;
  // Batches of episodes run in parallel and are appended in episode order (bounded memory).
  const int batch = 16 * threads;
  for (int first = 0; first < o.episodes; first += batch) {
    if (po.cancel && po.cancel->load()) return Status(StatusCode::kUnavailable, "planner data interrupted; no file written");
    const int n = std::min(batch, o.episodes - first);
    std::vector<Episode> eps(n);
    std::vector<EpisodeRecord> recs(n);
    std::vector<Status> errors(n);
    std::mutex mu;
    ParallelFor(n, threads, [&](int i, int w) {
      const int e = first + i;
      errors[i] = RunEpisode(*tasks[w], *policies[w], source, pairs[e], o.protocol,
                             DeriveKey({o.seed, static_cast<uint64_t>(e)}), &recs[i], &eps[i]);
      std::lock_guard lock(mu);
      ++done;
      successes += recs[i].success;
      bar.Update(done, "success " + std::to_string(successes) + "/" + std::to_string(done));
    });
    for (int i = 0; i < n; ++i) {
      PRISM_RETURN_IF_ERROR(errors[i].WithContext("episode " + std::to_string(first + i)));
      PRISM_RETURN_IF_ERROR(writer->Append(eps[i]));
    }
  }
  PlannerDataSummary s;
  s.episodes = o.episodes;
  s.frames = writer->frames();
  s.success_rate = static_cast<double>(successes) / o.episodes;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json attrs = {{"task", o.task},
                          {"seed", static_cast<int64_t>(o.seed)},
                          {"kind", "planner"},
                          {"source", source.path()},
                          {"source_seed", source.attributes().value("seed", nlohmann::json(nullptr))},
                          {"method", std::string(MethodName(o.method))},
                          {"K", o.planner.samples},
                          {"planner", o.planner.ToJson()},
                          {"protocol", o.protocol.ToJson()},
                          {"models_digest", po.models_digest},
                          {"planner_success_rate", s.success_rate},
                          {"expert_success_rate", s.success_rate},
                          {"action_dim", tasks[0]->action_dim()},
                          {"task_options", task_options},
                          {"render_style", tasks[0]->render_style()},
                          {"git_commit", prism::BuildCommit()}};
  PRISM_RETURN_IF_ERROR(writer->Finish(attrs));
  bar.Finish("planner success " + std::to_string(successes) + "/" + std::to_string(o.episodes));
  return s;
}

}  // namespace prism
