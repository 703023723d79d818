// WorldModelCost: the planner's CostFunction over the learned world model.
// cost(candidate) = || f(history, candidate)_H - z_goal ||^2, the squared L2
// distance between the embedding predicted after the last block and the goal
// embedding, summed over embedding dims; intermediate steps are not scored.
#pragma once

#include "common/nn/world_model.h"
#include "common/planning/planner.h"

namespace prism {

class WorldModelCost final : public CostFunction {
 public:
  // precision: the rollout GEMMs' (world_model.h; fp32 unless the planner config asks for bf16).
  explicit WorldModelCost(const WorldModel* model, Precision precision = Precision::kFp32)
      : model_(model), precision_(precision) {}
  // history: history * D values (oldest first); goal: D values.
  void Bind(const Eigen::Ref<const Eigen::VectorXf>& history, const Eigen::Ref<const Eigen::VectorXf>& goal) {
    history_ = history;
    goal_ = goal;
  }
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) override {
    model_->Rollout(history_, candidates, &ws_, &final_, precision_);
    costs = (final_.colwise() - goal_).colwise().squaredNorm().transpose();
  }

 private:
  const WorldModel* model_;
  Precision precision_;
  Eigen::VectorXf history_, goal_;
  RolloutWorkspace ws_;
  Eigen::MatrixXf final_;
};

}  // namespace prism
