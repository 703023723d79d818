#include "cli/toy_problem.h"

namespace prism::toy {
namespace {
const Eigen::Vector2f kObstacle(0.0f, 0.0f);
constexpr float kRadius = 0.5f;
}  // namespace

void ReachCost::Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& candidates, Eigen::Ref<Eigen::VectorXf> costs) {
  for (Eigen::Index k = 0; k < candidates.cols(); ++k) {
    Eigen::Vector2f p = Start();
    float penalty = 0;
    for (int t = 0; t < steps_; ++t) {
      p += kDt * candidates.col(k).segment<2>(2 * t);
      const float inside = kRadius - (p - kObstacle).norm();
      if (inside > 0) penalty += 10.0f * inside;
    }
    costs[k] = (p - Goal()).squaredNorm() + penalty;
  }
}

float ReachCost::Score(const Eigen::VectorXf& plan) {
  Eigen::VectorXf c(1);
  Evaluate(plan, c);
  return c[0];
}

DiagonalGaussian SyntheticPrior(const PlannerConfig& c, float sigma, float bias) {
  const int steps = c.horizon * c.action_block;
  DiagonalGaussian g{Eigen::VectorXf(steps * kActionDim), Eigen::VectorXf::Constant(steps * kActionDim, sigma)};
  // Up and over: first half rises to y = 0.7, second half descends to the goal.
  const Eigen::Vector2f via(0.0f, 0.75f);
  for (int t = 0; t < steps; ++t) {
    const bool first = t < steps / 2;
    const Eigen::Vector2f from = first ? ReachCost::Start() : via, to = first ? via : ReachCost::Goal();
    const int n = first ? steps / 2 : steps - steps / 2;
    const Eigen::Vector2f v = (to - from) / (kDt * static_cast<float>(n));
    g.mean.segment<2>(2 * t) = v + Eigen::Vector2f::Constant(bias);
  }
  return g;
}

}  // namespace prism::toy
