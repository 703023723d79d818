// OraclePolicy (oracle_mppi, oracle_cem): MPPI or CEM over the true simulator, the
// reference upper bounds for the learned world model's mppi and cem. Each candidate is simulated from the current
// state for H*B env steps on a private Task clone; its cost is the task's
// Distance() to the goal state after the last step (like the world-model cost,
// intermediate steps are not scored). Initialisation is vanilla (0, sigma_pi).
#pragma once

#include <memory>

#include "common/planning/action_scaler.h"
#include "common/planning/method.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"
#include "common/policy/policy.h"

namespace prism {

class OracleCost final : public CostFunction {
 public:
  OracleCost(std::unique_ptr<Task> sim, ActionScaler scaler) : sim_(std::move(sim)), scaler_(std::move(scaler)) {}
  void Bind(TaskState start, TaskState goal) {
    start_ = std::move(start);
    goal_ = std::move(goal);
  }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) override;

 private:
  std::unique_ptr<Task> sim_;
  ActionScaler scaler_;
  TaskState start_, goal_;
  Eigen::VectorXf raw_;
};

class OraclePolicy final : public Policy {
 public:
  // `method` is oracle_mppi or oracle_cem (anything else is an error); `scaler` maps the
  // planner's normalised actions to raw env actions (identity is fine).
  static StatusOr<std::unique_ptr<OraclePolicy>> Create(Method method, const PlannerConfig& config, const Task& task,
                                                        ActionScaler scaler);
  int image_size() const override { return 0; }
  Status Begin(const EpisodeGoal& goal, uint64_t episode_key) override;
  Status Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) override;

 private:
  OraclePolicy(const PlannerConfig& config, std::unique_ptr<Task> sim, ActionScaler scaler,
               std::unique_ptr<Planner> planner);
  PlannerConfig config_;
  ActionScaler scaler_;
  OracleCost cost_;
  std::unique_ptr<Planner> planner_;
  TaskState goal_;
  uint64_t episode_key_ = 0;
  PlanResult result_;
};

}  // namespace prism
