// LatentPlanner: one plan call of any world-model method (bc, mppi, mppi_warm,
// prism_mppi, prism_cem, cem), from embeddings to a normalised action plan.
//
//   1. (methods with a prior) (mu_p, sigma_p) = g([z_t ; z_g])
//   2. initial distribution by the method's init mode (none / warm_start / pog)
//   3. J iterations of MPPI or CEM over the world model (bc: return mu_p)
//
// Not thread-safe (it owns the planner's scratch); use one per thread.
#pragma once

#include <memory>
#include <vector>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/planning/method.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"
#include "common/latent/world_model_cost.h"

namespace prism {

struct PlanCallStats {
  double prior_ms = 0;  // prior-head forward + fusion
  double plan_ms = 0;   // the whole call
  float best_cost = 0;
};

// What one plan call saw, for checking another implementation against this one
// (bench/torch/plan_call.py --check): the initial distribution and, per iteration, the K
// candidates and their costs. Costs nothing when not asked for.
struct PlanTrace {
  DiagonalGaussian init;
  std::vector<Eigen::MatrixXf> candidates;  // per iteration: (H*B*A) x K, column 0 the current mean
  std::vector<Eigen::VectorXf> costs;       // per iteration: K
};

class LatentPlanner {
 public:
  // prior may be null only for methods that do not use one.
  static StatusOr<std::unique_ptr<LatentPlanner>> Create(Method method, const PlannerConfig& config,
                                                         const WorldModel* model, const PriorHead* prior);

  // history: config.history embeddings (oldest first, the last is z_t); goal: z_g.
  // `key` carries all randomness (derive it from seed, episode and call index).
  // Writes H*B*A normalised actions into *plan. `default_mean` (H*B*A values, null: 0) is the
  // planner's default mean mu_pi (prior_fusion.h), the reference's warm start across calls.
  // `trace` (null: none) records the call (PlanTrace).
  Status Plan(const Eigen::Ref<const Eigen::VectorXf>& history, const Eigen::Ref<const Eigen::VectorXf>& goal,
              uint64_t key, Eigen::VectorXf* plan, PlanCallStats* stats = nullptr,
              const Eigen::VectorXf* default_mean = nullptr, PlanTrace* trace = nullptr);

  // The task's action box in normalised space (A values each, low < high). With
  // config.clip_actions every candidate is clamped into it (tiled over H*B);
  // without, it is ignored. Fails on sizes that do not match the world model.
  Status SetActionBox(const Eigen::VectorXf& low, const Eigen::VectorXf& high);

  const PlannerConfig& config() const { return config_; }
  Method method() const { return method_; }

 private:
  LatentPlanner(Method method, const PlannerConfig& config, const WorldModel* model, const PriorHead* prior);

  Method method_;
  PlannerConfig config_;
  const WorldModel* model_;
  const PriorHead* prior_;
  int plan_size_;
  std::unique_ptr<Planner> planner_;
  WorldModelCost cost_;
  PriorWorkspace prior_ws_;
  DiagonalGaussian prior_out_, init_;
  PlanResult result_;
};

}  // namespace prism
