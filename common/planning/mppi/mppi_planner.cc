#include "common/planning/mppi/mppi_planner.h"

#include <cmath>

#include "common/planning/elites.h"
#include "common/util/random.h"

namespace prism {

void MppiPlanner::Plan(const DiagonalGaussian& init, uint64_t key, CostFunction& cost, PlanResult* out) {
  const Eigen::Index dim = init.mean.size();
  const int k = config_.samples;
  candidates_.resize(dim, k);
  costs_.resize(k);
  sampler_.Reserve(static_cast<int>(dim), k);
  current_ = init;
  for (int it = 0; it < config_.iterations; ++it) {
    sampler_.Sample(current_, DeriveKey({key, static_cast<uint64_t>(it)}), &candidates_);
    cost.Evaluate(candidates_, costs_);
    SelectLowest(costs_, config_.topk, &order_);
    const float c_min = costs_[order_[0]];
    current_.mean.setZero();
    double total = 0;
    for (int i : order_) {
      const float c = costs_[i];
      if (std::isnan(c)) continue;
      const float w = std::exp(-(c - c_min) / config_.temperature);
      current_.mean.noalias() += w * candidates_.col(i);
      total += w;
    }
    if (total > 0) current_.mean /= static_cast<float>(total);
    else current_.mean = candidates_.col(0);  // every rollout diverged: keep the old mean
    out->best_cost = c_min;
  }
  out->plan = current_.mean;
  out->stddev = current_.stddev;
  out->evaluations = config_.iterations * k;
}

}  // namespace prism
