#include "common/latent/latent_planner.h"

#include <chrono>

#include "common/planning/make_planner.h"
#include "common/planning/prior_fusion.h"

namespace prism {
namespace {

// Forwards to the world-model cost and keeps what it was asked and what it answered.
class RecordingCost final : public CostFunction {
 public:
  RecordingCost(CostFunction* inner, PlanTrace* trace) : inner_(inner), trace_(trace) {}
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) override {
    inner_->Evaluate(candidates, costs);
    trace_->candidates.emplace_back(candidates);
    trace_->costs.emplace_back(costs);
  }

 private:
  CostFunction* inner_;
  PlanTrace* trace_;
};

}  // namespace
namespace {
double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

LatentPlanner::LatentPlanner(Method method, const PlannerConfig& config, const WorldModel* model,
                             const PriorHead* prior)
    : method_(method), config_(config), model_(model), prior_(prior),
      plan_size_(config.PlanSize(model->config().action_dim)),
      planner_(MakePlanner(MethodOptimizer(method), config)), cost_(model, config.precision) {}

StatusOr<std::unique_ptr<LatentPlanner>> LatentPlanner::Create(Method method, const PlannerConfig& config,
                                                               const WorldModel* model, const PriorHead* prior) {
  PRISM_RETURN_IF_ERROR(config.Validate());
  if (!MethodUsesWorldModel(method) && method != Method::kBc)
    return InvalidArgument("method '" + std::string(MethodName(method)) + "' does not plan over a world model");
  if (model == nullptr) return InvalidArgument("LatentPlanner needs a world model");
  const WorldModelConfig& wm = model->config();
  if (config.action_block != wm.action_block)
    return InvalidArgument("planner action_block " + std::to_string(config.action_block) +
                           " differs from the world model's " + std::to_string(wm.action_block));
  if (MethodUsesPrior(method)) {
    if (prior == nullptr)
      return InvalidArgument("method '" + std::string(MethodName(method)) + "' needs a prior head (prior.safetensors)");
    const PriorHeadConfig& pc = prior->config();
    if (pc.embed_dim != wm.embed_dim || pc.action_dim != wm.action_dim || pc.action_block != wm.action_block ||
        pc.horizon != config.horizon)
      return InvalidArgument("prior head (D=" + std::to_string(pc.embed_dim) + ", H=" + std::to_string(pc.horizon) +
                             ", B=" + std::to_string(pc.action_block) + ", A=" + std::to_string(pc.action_dim) +
                             ") does not match world model / planner (D=" + std::to_string(wm.embed_dim) +
                             ", H=" + std::to_string(config.horizon) + ", B=" + std::to_string(wm.action_block) +
                             ", A=" + std::to_string(wm.action_dim) + ")");
  }
  return std::unique_ptr<LatentPlanner>(new LatentPlanner(method, config, model, prior));
}

Status LatentPlanner::SetActionBox(const Eigen::VectorXf& low, const Eigen::VectorXf& high) {
  const int a = model_->config().action_dim;
  if (low.size() != a || high.size() != a)
    return InvalidArgument("action box needs " + std::to_string(a) + " values per bound, got " +
                           std::to_string(low.size()) + " and " + std::to_string(high.size()));
  if (!(low.array() < high.array()).all()) return InvalidArgument("action box: every low bound must be below its high bound");
  if (!config_.clip_actions || !planner_) return Status::Ok();
  const Eigen::Index steps = plan_size_ / a;
  planner_->SetBounds(low.replicate(steps, 1), high.replicate(steps, 1));
  return Status::Ok();
}

Status LatentPlanner::Plan(const Eigen::Ref<const Eigen::VectorXf>& history,
                           const Eigen::Ref<const Eigen::VectorXf>& goal, uint64_t key, Eigen::VectorXf* plan,
                           PlanCallStats* stats, const Eigen::VectorXf* default_mean, PlanTrace* trace) {
  const auto t0 = std::chrono::steady_clock::now();
  const int d = model_->embed_dim();
  if (history.size() != static_cast<Eigen::Index>(model_->config().history) * d || goal.size() != d)
    return InvalidArgument("plan: history must hold " + std::to_string(model_->config().history) + " x " +
                           std::to_string(d) + " values and goal " + std::to_string(d));
  const InitMode mode = MethodInitMode(method_);
  const bool uses_prior = MethodUsesPrior(method_);
  if (uses_prior) prior_->Forward(history.tail(d), goal, &prior_ws_, &prior_out_);
  if (method_ == Method::kBc) {
    *plan = prior_out_.mean;
    if (stats) stats->prior_ms = stats->plan_ms = MsSince(t0);
    return Status::Ok();
  }
  PRISM_RETURN_IF_ERROR(InitialDistribution(mode, config_, plan_size_, uses_prior ? &prior_out_ : nullptr, &init_,
                                             default_mean));
  if (stats) stats->prior_ms = MsSince(t0);
  cost_.Bind(history, goal);
  if (trace != nullptr) {
    trace->init = init_;
    trace->candidates.clear();
    trace->costs.clear();
    RecordingCost recording(&cost_, trace);
    planner_->Plan(init_, key, recording, &result_);
  } else {
    planner_->Plan(init_, key, cost_, &result_);
  }
  *plan = result_.plan;
  if (stats) {
    stats->plan_ms = MsSince(t0);
    stats->best_cost = result_.best_cost;
  }
  return Status::Ok();
}

}  // namespace prism
