// OraclePolicy (oracle_mppi, oracle_cem): MPPI or CEM over the true simulator, the
// reference upper bounds for the learned world model's mppi and cem. Each candidate is simulated from the current
// state for H*B env steps on a private Task clone; its cost is the task's
// Distance() to the goal state after the last step (like the world-model cost,
// intermediate steps are not scored). Initialisation is vanilla (0, sigma_pi).
//
// The cost is the task's by default (OracleCostKind::kState). With a world model (kEmbedding) a candidate is
// scored instead by the learned planners' own cost on the true dynamics: the squared distance between the
// encoder's embedding of the final state's rendered frame and the goal frame's, ||h(render(s_T)) - h(goal)||^2
// (the same formula as WorldModelCost, with the true final state in place of the predicted one). Between
// oracle_cem (true dynamics, true cost) and cem (predicted dynamics, learned cost) it tells the predictor's share
// of a gap from the encoder's cost geometry's (`prism eval --oracle-cost embedding`). It renders and encodes
// every candidate (K frames per iteration), so it costs more than the state oracle.
#pragma once

#include <memory>
#include <string_view>

#include "common/nn/world_model.h"
#include "common/planning/action_scaler.h"
#include "common/planning/method.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"
#include "common/policy/policy.h"

namespace prism {

// What an oracle candidate is scored by after its last step (see the header comment).
enum class OracleCostKind { kState, kEmbedding };
std::string_view OracleCostName(OracleCostKind kind);    // "state", "embedding"
StatusOr<OracleCostKind> ParseOracleCost(std::string_view name);  // the error names the valid values

class OracleCost final : public CostFunction {
 public:
  // `encoder` null: the task's Distance(); else the embedding cost (goal_z set by Bind).
  OracleCost(std::unique_ptr<Task> sim, ActionScaler scaler, const WorldModel* encoder = nullptr)
      : sim_(std::move(sim)), scaler_(std::move(scaler)), encoder_(encoder) {}
  void Bind(TaskState start, TaskState goal, Eigen::VectorXf goal_z = {}) {
    start_ = std::move(start);
    goal_ = std::move(goal);
    goal_z_ = std::move(goal_z);
  }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) override;

 private:
  std::unique_ptr<Task> sim_;
  ActionScaler scaler_;
  const WorldModel* encoder_;
  TaskState start_, goal_;
  Eigen::VectorXf raw_, goal_z_, z_;
  Image frame_;
  EncoderWorkspace ws_;
};

class OraclePolicy final : public Policy {
 public:
  // `method` is oracle_mppi or oracle_cem (anything else is an error); `scaler` maps the
  // planner's normalised actions to raw env actions (identity is fine). kEmbedding needs `encoder` (its
  // action_dim must be the task's); kState ignores it.
  static StatusOr<std::unique_ptr<OraclePolicy>> Create(Method method, const PlannerConfig& config, const Task& task,
                                                        ActionScaler scaler,
                                                        OracleCostKind cost = OracleCostKind::kState,
                                                        const WorldModel* encoder = nullptr);
  // kEmbedding reads the goal frame at the encoder's size (and no observations: it plans from the state).
  int image_size() const override { return encoder_ ? encoder_->config().image_size : 0; }
  int observations_read() const override { return encoder_ ? 1 : Policy::observations_read(); }
  Status Begin(const EpisodeGoal& goal, uint64_t episode_key) override;
  Status Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) override;

 private:
  OraclePolicy(const PlannerConfig& config, std::unique_ptr<Task> sim, ActionScaler scaler,
               std::unique_ptr<Planner> planner, const WorldModel* encoder);
  PlannerConfig config_;
  ActionScaler scaler_;
  const WorldModel* encoder_;  // null: the state cost
  OracleCost cost_;
  EncoderWorkspace goal_ws_;
  Eigen::VectorXf goal_z_;
  std::unique_ptr<Planner> planner_;
  TaskState goal_;
  uint64_t episode_key_ = 0;
  PlanResult result_;
};

}  // namespace prism
