// A toy planning problem for `prism demo`: a 2-D point moved by velocity actions
// must reach a goal behind a round obstacle. Non-convex (the obstacle), cheap to
// score, and with a known-good synthetic prior, so every method can be compared
// without trained models.
#pragma once

#include <Eigen/Core>

#include "common/planning/planner.h"
#include "common/planning/planner_config.h"

namespace prism::toy {

constexpr int kActionDim = 2;
constexpr float kDt = 0.08f;  // position change per env step per unit action

class ReachCost final : public CostFunction {
 public:
  explicit ReachCost(const PlannerConfig& c) : steps_(c.horizon * c.action_block) {}
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) override;
  // Cost of a single flattened plan.
  float Score(const Eigen::VectorXf& plan);

  static Eigen::Vector2f Start() { return {-1.0f, 0.0f}; }
  static Eigen::Vector2f Goal() { return {1.0f, 0.0f}; }

 private:
  int steps_;
};

// A prior that knows to go around the obstacle (above it), with per-step std `sigma`
// and a constant bias `bias` added to every action: a stand-in for a trained head.
DiagonalGaussian SyntheticPrior(const PlannerConfig& c, float sigma, float bias);

}  // namespace prism::toy
