// LatentPolicy: a world-model method (bc, mppi, mppi_warm, prism_mppi, prism_cem,
// cem) as a Policy. It encodes an observation every B env steps, keeps the last
// `history` embeddings (planner.observed_history of them when set, e.g. 1 = only z_t;
// the predictor's other slots are padded with the oldest kept, as at an episode's
// start), plans with LatentPlanner, and returns the first receding_horizon blocks of
// the plan de-normalised with the action scaler. With planner.shift_warm_start the
// next call's default mean is the last plan's unexecuted tail, zero-padded.
#pragma once

#include <deque>
#include <memory>
#include <optional>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/latent/latent_planner.h"
#include "common/policy/policy.h"

namespace prism {

// The action scaler a plan is normalised with: the prior file's when there is a prior, else the world model's.
std::optional<ActionScaler> PlannerActionScaler(const WorldModel& model, const PriorHead* prior);

// Gives the planner the task's raw action bounds mapped through the scaler into
// normalised space; with planner.clip_actions it then samples inside them.
Status ApplyTaskActionBox(const Task& task, const ActionScaler& scaler, LatentPlanner* planner);

// The reference's warm start across plan calls: the values of `last_plan` after its first
// `executed` move to the front of *out, zeros after them (same size as last_plan).
void ShiftPlan(const Eigen::VectorXf& last_plan, Eigen::Index executed, Eigen::VectorXf* out);

// The predictor's history input (history * D values, oldest first) from the embeddings seen, oldest first
// (1 to `history` of them, each of size D): slot h holds seen[max(0, h - pad)], pad = history - seen.size(), so
// the slots before the first real frame repeat the oldest one, as at an episode's start. Allocates only when
// *out has another size. LatentPolicy and `prism probe --real-history` build their histories with it.
void AssembleHistory(const std::deque<Eigen::VectorXf>& seen, int history, Eigen::VectorXf* out);

class LatentPolicy final : public Policy {
 public:
  // The scaler comes from the prior file when there is one, else from the world-model file.
  // `task` gives the action box for config.clip_actions (null: no box).
  static StatusOr<std::unique_ptr<LatentPolicy>> Create(Method method, const PlannerConfig& config,
                                                        const WorldModel* model, const PriorHead* prior,
                                                        const Task* task = nullptr);

  int image_size() const override { return model_->config().image_size; }
  int observe_every() const override { return model_->config().action_block; }
  int observations_read() const override;  // the embeddings kept: planner.observed_history, else the model's history
  Status Begin(const EpisodeGoal& goal, uint64_t episode_key) override;
  Status Observe(const Image& observation) override;
  Status Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) override;

  // The predictor's history input of the last Act (history * D values, oldest first) and that
  // call's normalised plan (H*B*A values): for tests and probes.
  const Eigen::VectorXf& last_history() const { return history_; }
  const Eigen::VectorXf& last_plan() const { return plan_; }

 private:
  LatentPolicy(std::unique_ptr<LatentPlanner> planner, const WorldModel* model, ActionScaler scaler);
  std::unique_ptr<LatentPlanner> planner_;
  const WorldModel* model_;
  ActionScaler scaler_;
  EncoderWorkspace enc_ws_;
  Eigen::VectorXf goal_, z_, history_, plan_, shifted_;
  bool has_last_plan_ = false;  // plan_ holds this episode's previous plan (for shift_warm_start)
  std::deque<Eigen::VectorXf> seen_;
  uint64_t episode_key_ = 0;
};

}  // namespace prism
