#include "common/policy/latent_policy.h"

#include <algorithm>
#include <cassert>

#include "common/util/random.h"

namespace prism {

std::optional<ActionScaler> PlannerActionScaler(const WorldModel& model, const PriorHead* prior) {
  if (prior != nullptr) return prior->scaler();
  return model.scaler();
}

Status ApplyTaskActionBox(const Task& task, const ActionScaler& scaler, LatentPlanner* planner) {
  Eigen::VectorXf low = task.action_low(), high = task.action_high();
  scaler.Transform(low.data(), 1);
  scaler.Transform(high.data(), 1);  // the scale is positive, so the order holds
  return planner->SetActionBox(low, high);
}

LatentPolicy::LatentPolicy(std::unique_ptr<LatentPlanner> planner, const WorldModel* model, ActionScaler scaler)
    : planner_(std::move(planner)), model_(model), scaler_(std::move(scaler)) {}

StatusOr<std::unique_ptr<LatentPolicy>> LatentPolicy::Create(Method method, const PlannerConfig& config,
                                                             const WorldModel* model, const PriorHead* prior,
                                                             const Task* task) {
  PRISM_ASSIGN_OR_RETURN(auto planner, LatentPlanner::Create(method, config, model, prior));
  const std::optional<ActionScaler> scaler = PlannerActionScaler(*model, prior);
  if (!scaler)
    return InvalidArgument("method '" + std::string(MethodName(method)) +
                           "' needs the action scaler: the world-model file has no 'scaler' metadata and no prior was given");
  if (task != nullptr) PRISM_RETURN_IF_ERROR(ApplyTaskActionBox(*task, *scaler, planner.get()));
  return std::unique_ptr<LatentPolicy>(new LatentPolicy(std::move(planner), model, *scaler));
}

void ShiftPlan(const Eigen::VectorXf& last_plan, Eigen::Index executed, Eigen::VectorXf* out) {
  const Eigen::Index n = last_plan.size(), keep = std::max<Eigen::Index>(0, n - executed);
  out->setZero(n);
  out->head(keep) = last_plan.tail(keep);
}

void AssembleHistory(const std::deque<Eigen::VectorXf>& seen, int history, Eigen::VectorXf* out) {
  assert(!seen.empty() && "AssembleHistory needs at least one embedding");
  const Eigen::Index d = seen.front().size();
  out->resize(static_cast<Eigen::Index>(history) * d);
  const int pad = history - static_cast<int>(seen.size());
  for (int h = 0; h < history; ++h) out->segment(static_cast<Eigen::Index>(h) * d, d) = seen[static_cast<size_t>(std::max(0, h - pad))];
}

Status LatentPolicy::Begin(const EpisodeGoal& goal, uint64_t episode_key) {
  episode_key_ = episode_key;
  seen_.clear();
  has_last_plan_ = false;
  return model_->Encode(goal.image, &enc_ws_, &goal_);
}

int LatentPolicy::observations_read() const {
  return planner_->config().observed_history > 0 ? std::min(planner_->config().observed_history, model_->config().history)
                                                 : model_->config().history;
}

Status LatentPolicy::Observe(const Image& observation) {
  PRISM_RETURN_IF_ERROR(model_->Encode(observation, &enc_ws_, &z_));
  seen_.push_back(z_);
  const int keep = observations_read();
  while (static_cast<int>(seen_.size()) > keep) seen_.pop_front();
  return Status::Ok();
}

Status LatentPolicy::Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) {
  if (seen_.empty()) return FailedPrecondition("LatentPolicy::Act before any observation");
  AssembleHistory(seen_, model_->config().history, &history_);
  PlanCallStats ps;
  const PlannerConfig& c = planner_->config();
  const int a = task.action_dim(), steps = c.ExecutedBlocks() * c.action_block;
  const Eigen::VectorXf* default_mean = nullptr;
  if (c.shift_warm_start && has_last_plan_) {
    // The reference's warm start: the unexecuted tail of the last plan moves to the front, zeros after it.
    ShiftPlan(plan_, static_cast<Eigen::Index>(steps) * a, &shifted_);
    default_mean = &shifted_;
  }
  PRISM_RETURN_IF_ERROR(planner_->Plan(history_, goal_, DeriveKey({episode_key_, static_cast<uint64_t>(call_index)}),
                                       &plan_, &ps, default_mean));
  has_last_plan_ = true;
  *actions = Eigen::Map<const Eigen::MatrixXf>(plan_.data(), a, steps);
  scaler_.Inverse(actions->data(), steps);
  if (stats) {
    stats->plan_ms = ps.plan_ms;
    stats->prior_ms = ps.prior_ms;
  }
  return Status::Ok();
}

}  // namespace prism
