// MPPI with a fixed sampling std (the reference stack's MPPI, protocol.md section 1).
//
// Each of J iterations: sample K candidates around (mean, std) with candidate 0 =
// mean; score them; keep the top-k lowest costs; set
//   mean <- sum_i w_i a_i / sum_i w_i,  w_i = exp(-(c_i - c_min) / lambda).
// The std is never updated: for PRISM-MPPI the prior's per-coordinate confidence
// (sigma_fused) is the sampling width for all J iterations.
#pragma once

#include <vector>

#include "common/planning/gaussian_sampler.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"

namespace prism {

class MppiPlanner final : public Planner {
 public:
  explicit MppiPlanner(const PlannerConfig& config) : config_(config) {}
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
  std::vector<int> order_;
};

}  // namespace prism
