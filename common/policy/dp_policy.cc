#include "common/policy/dp_policy.h"

#include <chrono>

#include "common/util/random.h"

namespace prism {

StatusOr<std::unique_ptr<DpPolicy>> DpPolicy::Create(const WorldModel* model, const DiffusionPolicy* dp, const Task& task) {
  if (model == nullptr || dp == nullptr)
    return FailedPrecondition("method 'dp' needs wm.safetensors and dp.safetensors in the model set (train it with prism train-dp)");
  if (dp->config().embed_dim != model->embed_dim() || dp->config().unet.action_dim != task.action_dim())
    return InvalidArgument("the diffusion policy (embed_dim " + std::to_string(dp->config().embed_dim) + ", action_dim " +
                           std::to_string(dp->config().unet.action_dim) + ") does not fit the world model (embed_dim " +
                           std::to_string(model->embed_dim()) + ") and task '" + std::string(task.name()) + "' (action_dim " +
                           std::to_string(task.action_dim()) + ")");
  return std::unique_ptr<DpPolicy>(new DpPolicy(model, dp));
}

Status DpPolicy::Begin(const EpisodeGoal& goal, uint64_t episode_key) {
  episode_key_ = episode_key;
  observed_ = false;
  return model_->Encode(goal.image, &enc_ws_, &goal_);
}

Status DpPolicy::Observe(const Image& observation) {
  observed_ = true;
  return model_->Encode(observation, &enc_ws_, &z_);
}

Status DpPolicy::Act(const Task& task, int call_index, Eigen::MatrixXf* actions, ActStats* stats) {
  (void)task;
  if (!observed_) return FailedPrecondition("DpPolicy::Act before any observation");
  const auto t0 = std::chrono::steady_clock::now();
  PRISM_RETURN_IF_ERROR(dp_->Act(z_, goal_, DeriveKey({episode_key_, static_cast<uint64_t>(call_index)}), actions));
  if (stats) {
    stats->plan_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    stats->prior_ms = 0;
  }
  return Status::Ok();
}

}  // namespace prism
