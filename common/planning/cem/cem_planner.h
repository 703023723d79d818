// The cross-entropy method (the reference stack's CEM, protocol.md section 1).
//
// Each of J iterations: sample K candidates around (mean, std) with candidate 0 =
// mean; score them; take the top-k elites; refit
//   mean <- elite mean,  std <- max(elite std (unbiased, n - 1), sigma_floor)
// (with config.cem_std_floor false, as the reference solver: std <- elite std, no floor).
// Unlike MPPI the std shrinks as the elites agree, which is what collapses a
// biased prior at small K (the paper's planner ablation).
#pragma once

#include <vector>

#include "common/planning/gaussian_sampler.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"

namespace prism {

class CemPlanner final : public Planner {
 public:
  explicit CemPlanner(const PlannerConfig& config) : config_(config) {}
  void Plan(const DiagonalGaussian& init, uint64_t key, CostFunction& cost, PlanResult* out) override;
  void SetBounds(Eigen::VectorXf low, Eigen::VectorXf high) override {
    sampler_.SetBounds(std::move(low), std::move(high));
  }

 private:
  PlannerConfig config_;
  GaussianSampler sampler_;
  DiagonalGaussian current_;
  Eigen::MatrixXf candidates_;
  Eigen::VectorXf costs_;
  Eigen::VectorXf sum_sq_;
  std::vector<int> order_;
};

}  // namespace prism
