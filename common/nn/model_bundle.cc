#include "common/nn/model_bundle.h"

namespace prism {

StatusOr<ModelBundle> ModelBundle::Load(const std::string& dir, bool need_prior) {
  ModelBundle b;
  PRISM_ASSIGN_OR_RETURN(WorldModel wm, WorldModel::Load(dir + "/wm.safetensors"));
  b.world_model = std::make_shared<const WorldModel>(std::move(wm));
  if (need_prior) {
    PRISM_ASSIGN_OR_RETURN(PriorHead p, PriorHead::Load(dir + "/prior.safetensors"));
    b.prior = std::make_shared<const PriorHead>(std::move(p));
  }
  return b;
}

}  // namespace prism
