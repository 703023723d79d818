#include "common/policy/oracle_policy.h"

#include <chrono>

#include "common/planning/cem/cem_planner.h"
#include "common/planning/mppi/mppi_planner.h"
#include "common/planning/prior_fusion.h"
#include "common/util/random.h"

namespace prism {

std::string_view OracleCostName(OracleCostKind kind) { return kind == OracleCostKind::kState ? "state" : "embedding"; }

StatusOr<OracleCostKind> ParseOracleCost(std::string_view name) {
  if (name == "state") return OracleCostKind::kState;
  if (name == "embedding") return OracleCostKind::kEmbedding;
  return InvalidArgument("oracle cost '" + std::string(name) + "' is not one of: state, embedding");
}

void OracleCost::Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) {
  const int a = sim_->action_dim();
  const Eigen::Index steps = candidates.rows() / a;
  for (Eigen::Index k = 0; k < candidates.cols(); ++k) {
    raw_ = candidates.col(k);
    scaler_.Inverse(raw_.data(), steps);
    if (!sim_->SetState(start_).ok()) {
      costs[k] = NAN;
      continue;
    }
    for (Eigen::Index t = 0; t < steps; ++t) sim_->Step(raw_.data() + t * a);
    if (!encoder_)
      costs[k] = static_cast<float>(sim_->Distance(goal_));
    else if (sim_->Render(encoder_->config().image_size, &frame_).ok() && encoder_->Encode(frame_, &ws_, &z_).ok())
      costs[k] = (z_ - goal_z_).squaredNorm();
    else
      costs[k] = NAN;
  }
}

OraclePolicy::OraclePolicy(const PlannerConfig& config, std::unique_ptr<Task> sim, ActionScaler scaler,
                           std::unique_ptr<Planner> planner, const WorldModel* encoder)
    : config_(config),
      scaler_(scaler),
      encoder_(encoder),
      cost_(std::move(sim), std::move(scaler), encoder),
      planner_(std::move(planner)) {}

StatusOr<std::unique_ptr<OraclePolicy>> OraclePolicy::Create(Method method, const PlannerConfig& config, const Task& task,
                                                             ActionScaler scaler, OracleCostKind cost,
                                                             const WorldModel* encoder) {
  PRISM_RETURN_IF_ERROR(config.Validate());
  if (!MethodIsOracle(method))
    return InvalidArgument("oracle: method '" + std::string(MethodName(method)) + "' is not an oracle (oracle_mppi, oracle_cem)");
  std::unique_ptr<Planner> planner;
  if (MethodOptimizer(method) == Optimizer::kCem)
    planner = std::make_unique<CemPlanner>(config);
  else
    planner = std::make_unique<MppiPlanner>(config);
  if (scaler.dim() != task.action_dim())
    return InvalidArgument("oracle: scaler has " + std::to_string(scaler.dim()) + " dims, task '" +
                           std::string(task.name()) + "' has " + std::to_string(task.action_dim()));
  if (cost == OracleCostKind::kState) encoder = nullptr;
  if (cost == OracleCostKind::kEmbedding) {
    if (!encoder) return InvalidArgument("oracle: the embedding cost needs a world model (its encoder scores the frames)");
    if (encoder->config().action_dim != task.action_dim())
      return InvalidArgument("oracle: world model has action_dim " + std::to_string(encoder->config().action_dim) +
                             ", task '" + std::string(task.name()) + "' has " + std::to_string(task.action_dim()));
  }
  return std::unique_ptr<OraclePolicy>(
      new OraclePolicy(config, task.Clone(), std::move(scaler), std::move(planner), encoder));
}

Status OraclePolicy::Begin(const EpisodeGoal& goal, uint64_t episode_key) {
  goal_ = goal.state;
  episode_key_ = episode_key;
  if (encoder_) return encoder_->Encode(goal.image, &goal_ws_, &goal_z_);
  return Status::Ok();
}

Status OraclePolicy::Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const int a = task.action_dim();
  DiagonalGaussian init;
  PRISM_RETURN_IF_ERROR(InitialDistribution(InitMode::kNone, config_, config_.PlanSize(a), nullptr, &init));
  cost_.Bind(task.GetState(), goal_, goal_z_);
  planner_->Plan(init, DeriveKey({episode_key_, static_cast<uint64_t>(call_index)}), cost_, &result_);
  const int steps = config_.ExecutedBlocks() * config_.action_block;
  *actions = Eigen::Map<const Eigen::MatrixXf>(result_.plan.data(), a, steps);
  scaler_.Inverse(actions->data(), steps);
  if (stats) stats->plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return Status::Ok();
}

}  // namespace prism
