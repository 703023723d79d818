#include "common/nn/model_bundle.h"

#include "common/util/file_io.h"

namespace prism {

StatusOr<ModelBundle> ModelBundle::Load(const std::string& dir, bool need_prior, bool need_dp) {
  ModelBundle b;
  const std::string wm_path = dir + "/wm.safetensors";
  PRISM_ASSIGN_OR_RETURN(WorldModel wm, WorldModel::Load(wm_path));
  b.world_model = std::make_shared<const WorldModel>(std::move(wm));
  if (need_prior) {
    PRISM_ASSIGN_OR_RETURN(PriorHead p, PriorHead::Load(dir + "/prior.safetensors"));
    b.prior = std::make_shared<const PriorHead>(std::move(p));
  }
  if (need_dp) {
    const std::string dp_path = dir + "/dp.safetensors";
    PRISM_ASSIGN_OR_RETURN(DiffusionPolicy dp, DiffusionPolicy::Load(dp_path));
    const WorldModelConfig& wc = b.world_model->config();
    if (dp.config().embed_dim != wc.embed_dim || dp.config().unet.action_dim != wc.action_dim)
      return InvalidArgument("'" + dp_path + "' (embed_dim " + std::to_string(dp.config().embed_dim) + ", action_dim " +
                             std::to_string(dp.config().unet.action_dim) + ") does not fit '" + wm_path + "' (embed_dim " +
                             std::to_string(wc.embed_dim) + ", action_dim " + std::to_string(wc.action_dim) + ")");
    if (!dp.encoder_digest().empty()) {  // trained on embeddings: any world model with the same encoder fits
      PRISM_ASSIGN_OR_RETURN(std::string digest, EncoderDigest(wm_path));
      if (digest != dp.encoder_digest())
        return FailedPrecondition("'" + dp_path + "' was trained on the embeddings of another encoder (encoder digest " +
                                  dp.encoder_digest() + ", '" + wm_path + "' has " + digest +
                                  "): retrain it with prism train-dp --wm " + wm_path);
    } else if (!dp.world_model_digest().empty()) {
      PRISM_ASSIGN_OR_RETURN(std::string digest, FileDigest(wm_path));
      if (digest != dp.world_model_digest())
        return FailedPrecondition("'" + dp_path + "' was trained on the embeddings of another world model (digest " +
                                  dp.world_model_digest() + ", '" + wm_path + "' is " + digest +
                                  "): retrain it with prism train-dp --wm " + wm_path);
    }
    b.dp = std::make_shared<const DiffusionPolicy>(std::move(dp));
  }
  return b;
}

StatusOr<ModelBundle> ModelBundle::LoadFor(const std::string& dir, Method method) {
  return Load(dir, MethodUsesPrior(method), MethodUsesDiffusionPolicy(method));
}

}  // namespace prism
