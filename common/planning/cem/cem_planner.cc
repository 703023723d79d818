#include "common/planning/cem/cem_planner.h"

#include <cmath>

#include "common/planning/elites.h"
#include "common/util/random.h"

namespace prism {

void CemPlanner::Plan(const DiagonalGaussian& init, uint64_t key, CostFunction& cost, PlanResult* out) {
  const Eigen::Index dim = init.mean.size();
  const int k = config_.samples;
  candidates_.resize(dim, k);
  costs_.resize(k);
  sum_sq_.resize(dim);
  sampler_.Reserve(static_cast<int>(dim), k);
  current_ = init;
  const float floor = config_.cem_std_floor ? config_.sigma_floor : 0.0f;
  for (int it = 0; it < config_.iterations; ++it) {
    sampler_.Sample(current_, DeriveKey({key, static_cast<uint64_t>(it)}), &candidates_);
    cost.Evaluate(candidates_, costs_);
    SelectLowest(costs_, config_.topk, &order_);
    out->best_cost = costs_[order_[0]];
    const float n = static_cast<float>(order_.size());
    current_.mean.setZero();
    for (int i : order_) current_.mean += candidates_.col(i);
    current_.mean /= n;
    if (order_.size() > 1) {
      sum_sq_.setZero();
      for (int i : order_) sum_sq_.array() += (candidates_.col(i) - current_.mean).array().square();
      current_.stddev = (sum_sq_.array() / (n - 1)).sqrt().max(floor).matrix();
    } else {
      current_.stddev.setConstant(floor);
    }
  }
  out->plan = current_.mean;
  out->stddev = current_.stddev;
  out->evaluations = config_.iterations * k;
}

}  // namespace prism
