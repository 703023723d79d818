#include "common/evaluation/evaluation.h"

#include <atomic>
#include <cmath>
#include <chrono>
#include <mutex>

#include "common/policy/dp_policy.h"
#include "common/policy/latent_policy.h"
#include "common/policy/oracle_policy.h"
#include "common/util/progress.h"
#include "common/util/random.h"
#include "common/util/thread_pool.h"

namespace prism {

Status AppendFrame(Task& task, int image_size, const float* action, Episode* episode, Image* scratch) {
  PRISM_RETURN_IF_ERROR(task.Render(image_size, scratch));
  episode->pixels.insert(episode->pixels.end(), scratch->rgb.begin(), scratch->rgb.end());
  const std::vector<float> s = task.ObservationState();
  episode->states.insert(episode->states.end(), s.begin(), s.end());
  const TaskState sim = task.GetState();
  episode->sim_states.insert(episode->sim_states.end(), sim.begin(), sim.end());
  const int a = task.action_dim();
  if (action) episode->actions.insert(episode->actions.end(), action, action + a);
  else episode->actions.insert(episode->actions.end(), a, NAN);
  ++episode->frames;
  return Status::Ok();
}

Status RunEpisode(Task& task, Policy& policy, const EpisodeDataset& data, const StartGoal& sg,
                  const EvalProtocol& protocol, uint64_t episode_key, EpisodeRecord* out, Episode* recording) {
  out->start_row = sg.start_row;
  out->goal_row = sg.goal_row;
  out->distance_at_plan.clear();
  task.Reset(DeriveKey({episode_key, 0x7E5E7}));
  EpisodeGoal goal;
  goal.state = data.SimState(sg.goal_row);
  const int size = policy.image_size();
  if (size > 0 && protocol.stored_frames && data.image_size() != size)
    return FailedPrecondition("protocol.stored_frames needs the dataset's frames at the model's image size: '" +
                              data.path() + "' stores " + std::to_string(data.image_size()) + " px, the model takes " +
                              std::to_string(size));
  if (size > 0) {
    if (protocol.stored_frames) {
      PRISM_RETURN_IF_ERROR(data.ReadImage(sg.goal_row, &goal.image));
    } else {
      PRISM_RETURN_IF_ERROR(task.SetState(goal.state).WithContext("goal state of row " + std::to_string(sg.goal_row)));
      PRISM_RETURN_IF_ERROR(task.Render(size, &goal.image));
    }
  }
  PRISM_RETURN_IF_ERROR(task.SetState(data.SimState(sg.start_row)).WithContext("start state of row " + std::to_string(sg.start_row)));
  if (protocol.set_state_substep) task.SettleAfterSetState();
  PRISM_RETURN_IF_ERROR(policy.Begin(goal, episode_key));
  Eigen::MatrixXf actions;
  Eigen::Index next = 0;
  Image obs, frame;
  auto record = [&](const float* action) { return AppendFrame(task, data.image_size(), action, recording, &frame); };
  if (recording) {
    *recording = Episode();
    recording->image_size = data.image_size();
  }
  const int every = std::max(1, policy.observe_every()), window = std::max(1, policy.observations_read());
  // Whether the observation at step t (a multiple of `every`) is one the next Act reads (policy.h): that Act comes
  // at step t + the actions left, within the budget, and fewer than `window` observations come after t up to it.
  auto read = [&](int t) {
    const int act_at = t + static_cast<int>(actions.cols() - std::min(next, actions.cols()));
    return act_at < protocol.budget && act_at / every - t / every < window;
  };
  double plan_ms_total = 0, prior_ms_total = 0;
  for (int t = 0; t < protocol.budget; ++t) {
    if (size > 0 && t % every == 0 && read(t)) {
      if (t == 0 && protocol.stored_frames) PRISM_RETURN_IF_ERROR(data.ReadImage(sg.start_row, &obs));
      else PRISM_RETURN_IF_ERROR(task.Render(size, &obs));
      PRISM_RETURN_IF_ERROR(policy.Observe(obs));
    }
    if (next >= actions.cols()) {
      out->distance_at_plan.push_back(task.Distance(goal.state));
      ActStats stats;
      PRISM_RETURN_IF_ERROR(policy.Act(task, out->plan_calls, &actions, &stats));
      if (actions.cols() == 0 || actions.rows() != task.action_dim())
        return Internal("policy returned an empty or malformed action chunk");
      ++out->plan_calls;
      plan_ms_total += stats.plan_ms;
      prior_ms_total += stats.prior_ms;
      next = 0;
    }
    if (recording) PRISM_RETURN_IF_ERROR(record(actions.col(next).data()));
    task.Step(actions.col(next++).data());
    out->steps = t + 1;
    if (task.IsSuccess(goal.state)) {
      out->success = true;
      out->steps_to_success = t + 1;
      break;
    }
  }
  out->final_distance = task.Distance(goal.state);
  out->distance_at_plan.push_back(out->final_distance);
  out->ms_per_plan = out->plan_calls ? plan_ms_total / out->plan_calls : 0.0;
  out->prior_ms_per_plan = out->plan_calls ? prior_ms_total / out->plan_calls : 0.0;
  if (recording) {
    PRISM_RETURN_IF_ERROR(record(nullptr));
    recording->expert_success = out->success;
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<Policy>> MakePolicy(Method method, const PlannerConfig& config, const ModelBundle& models,
                                             const Task& task, const ActionScaler& dataset_scaler,
                                             OracleCostKind oracle_cost) {
  if (MethodIsOracle(method)) {
    PRISM_ASSIGN_OR_RETURN(auto p, OraclePolicy::Create(method, config, task, dataset_scaler, oracle_cost,
                                                        models.world_model.get()));
    return std::unique_ptr<Policy>(std::move(p));
  }
  if (oracle_cost != OracleCostKind::kState)
    return InvalidArgument("the embedding cost is an oracle's option (oracle_mppi, oracle_cem), not method '" +
                           std::string(MethodName(method)) + "'s");
  if (!models.world_model) return FailedPrecondition("method '" + std::string(MethodName(method)) + "' needs models (--models DIR)");
  if (models.world_model->config().action_dim != task.action_dim())
    return InvalidArgument("world model has action_dim " + std::to_string(models.world_model->config().action_dim) +
                           ", task '" + std::string(task.name()) + "' has " + std::to_string(task.action_dim()));
  if (MethodUsesDiffusionPolicy(method)) {
    PRISM_ASSIGN_OR_RETURN(auto p, DpPolicy::Create(models.world_model.get(), models.dp.get(), task));
    return std::unique_ptr<Policy>(std::move(p));
  }
  PRISM_ASSIGN_OR_RETURN(auto p, LatentPolicy::Create(method, config, models.world_model.get(),
                                                      MethodUsesPrior(method) ? models.prior.get() : nullptr, &task));
  return std::unique_ptr<Policy>(std::move(p));
}

StatusOr<EpisodeWorkers> MakeEpisodeWorkers(const EvalOptions& o, int threads, const ModelBundle& models,
                                            const ActionScaler& dataset_scaler) {
  EpisodeWorkers w;
  const PlannerConfig planner = ProtocolPlanner(o.protocol, o.method, o.planner);
  for (int i = 0; i < threads; ++i) {
    PRISM_ASSIGN_OR_RETURN(auto t, o.make_task ? o.make_task() : MakeTask(o.task, o.task_options));
    PRISM_ASSIGN_OR_RETURN(auto p, MakePolicy(o.method, planner, models, *t, dataset_scaler, o.oracle_cost));
    w.tasks.push_back(std::move(t));
    w.policies.push_back(std::move(p));
  }
  return w;
}

nlohmann::json EvalResult::ToJson() const {
  nlohmann::json eps = nlohmann::json::array();
  for (const auto& r : records) eps.push_back(r.ToJson());
  return {{"success_rate", success_rate}, {"ms_per_plan_mean", ms_per_plan_mean}, {"seconds", seconds}, {"episodes", eps}};
}

StatusOr<EvalResult> RunEvaluation(const EvalOptions& o, const EpisodeDataset& data, const ModelBundle& models) {
  PRISM_RETURN_IF_ERROR(o.planner.Validate());
  if (o.episodes < 1) return InvalidArgument("eval: episodes must be >= 1");
  if (o.first_episode < 0) return InvalidArgument("eval: first_episode must be >= 0");
  if (!data.task().empty() && data.task() != o.task)
    return InvalidArgument("evaluation set '" + data.path() + "' was collected for task '" + data.task() + "', not '" + o.task + "'");
  PRISM_ASSIGN_OR_RETURN(std::vector<StartGoal> all, ChooseStartGoals(data, o.protocol, o.seed, o.first_episode + o.episodes));
  PRISM_ASSIGN_OR_RETURN(ActionScaler scaler, ActionScaler::Fit(data.actions()));
  const int threads = std::max(1, std::min(o.threads, o.episodes));
  PRISM_ASSIGN_OR_RETURN(EpisodeWorkers workers, MakeEpisodeWorkers(o, threads, models, scaler));
  auto& tasks = workers.tasks;
  auto& policies = workers.policies;
  EvalResult result;
  result.records.resize(o.episodes);
  std::vector<Status> errors(o.episodes);
  const auto t0 = std::chrono::steady_clock::now();
  ProgressBar bar("eval " + o.task + " " + std::string(MethodName(o.method)), o.episodes, o.progress);
  std::mutex mu;
  int finished = 0, successes = 0;
  // No episode starts once one has failed or the caller interrupts. Episodes start in index order, so every
  // episode below a failed one has run and the lowest-index error reported below is the same on any thread count.
  std::atomic<bool> interrupted{false}, failed{false};
  ParallelFor(o.episodes, threads, [&](int i, int w) {
    if (failed.load()) return;
    if (interrupted.load() || (o.interrupt && o.interrupt())) {
      interrupted = true;
      return;
    }
    const int episode = o.first_episode + i;
    EpisodeRecord& r = result.records[i];
    r.episode = episode;
    errors[i] = RunEpisode(*tasks[w], *policies[w], data, all[episode], o.protocol,
                           DeriveKey({o.seed, static_cast<uint64_t>(episode)}), &r);
    if (!errors[i].ok()) failed = true;
    std::lock_guard lock(mu);
    ++finished;
    successes += r.success;
    bar.Update(finished, "success " + std::to_string(successes) + "/" + std::to_string(finished));
  });
  for (int i = 0; i < o.episodes; ++i)
    if (!errors[i].ok()) return errors[i].WithContext("episode " + std::to_string(o.first_episode + i));
  if (interrupted) return Status(StatusCode::kUnavailable, "interrupted");
  int ok = 0, calls = 0;
  double ms = 0;
  for (const auto& r : result.records) {
    ok += r.success;
    calls += r.plan_calls;
    ms += r.ms_per_plan * r.plan_calls;
  }
  result.success_rate = static_cast<double>(ok) / o.episodes;
  result.ms_per_plan_mean = calls ? ms / calls : 0;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.Finish("success rate " + std::to_string(result.success_rate));
  return result;
}

}  // namespace prism
