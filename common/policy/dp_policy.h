// DpPolicy: method `dp` as a Policy — the diffusion policy of common/nn/diffusion_policy.h executed outright,
// no planning (the paper's planner-free Diffusion Policy baseline, issue 13).
//
// Begin encodes the goal observation once (z_g, the world model's encoder). The runner hands it the current
// observation every `execute` env steps, exactly when the previous chunk is used up; Act encodes it (z_t) and
// returns a fresh chunk of `execute` raw env actions, DDIM-sampled from DeriveKey(episode_key, call_index), so an
// episode is a pure function of its key, on any number of threads.
// ActStats: plan_ms = the whole chunk call (10 denoising steps), prior_ms = 0.
#pragma once

#include <memory>

#include "common/nn/diffusion_policy.h"
#include "common/nn/world_model.h"
#include "common/policy/policy.h"

namespace prism {

class DpPolicy final : public Policy {
 public:
  // The models must outlive the policy; their sizes must agree (ModelBundle::Load checks files).
  static StatusOr<std::unique_ptr<DpPolicy>> Create(const WorldModel* model, const DiffusionPolicy* dp, const Task& task);

  int image_size() const override { return model_->config().image_size; }
  int observe_every() const override { return dp_->config().execute; }
  int observations_read() const override { return 1; }  // only z_t
  Status Begin(const EpisodeGoal& goal, uint64_t episode_key) override;
  Status Observe(const Image& observation) override;
  Status Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) override;

 private:
  DpPolicy(const WorldModel* model, const DiffusionPolicy* dp) : model_(model), dp_(dp) {}
  const WorldModel* model_;
  const DiffusionPolicy* dp_;
  EncoderWorkspace enc_ws_;
  Eigen::VectorXf goal_, z_;
  bool observed_ = false;
  uint64_t episode_key_ = 0;
};

}  // namespace prism
