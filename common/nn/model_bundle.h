// ModelBundle: a model set loaded for planning, read-only and shared by every episode thread.
//
// A model set is a folder: wm.safetensors (the world model, always), prior.safetensors (the prior head, for
// methods that use one) and dp.safetensors (the diffusion policy, method dp; it must have been trained on the
// embeddings of this folder's encoder: EncoderDigest, world_model.h). Workers name sets and digest their files (common/contract/model_ref.h).
#pragma once

#include <memory>
#include <string>

#include "common/nn/diffusion_policy.h"
#include "common/nn/prior_head.h"
#include "common/planning/method.h"
#include "common/nn/world_model.h"
#include "common/util/status.h"

namespace prism {

struct ModelBundle {
  std::shared_ptr<const WorldModel> world_model;
  std::shared_ptr<const PriorHead> prior;  // null unless loaded with need_prior
  std::shared_ptr<const DiffusionPolicy> dp;  // null unless loaded with need_dp
  // Loads <dir>/wm.safetensors and, when asked, <dir>/prior.safetensors and <dir>/dp.safetensors (strict, named
  // errors; a dp file whose embedding or action sizes, or whose recorded encoder digest (older files: the whole
  // world-model file's digest), differ from wm.safetensors is refused).
  static StatusOr<ModelBundle> Load(const std::string& dir, bool need_prior, bool need_dp = false);
  // The files `method` needs.
  static StatusOr<ModelBundle> LoadFor(const std::string& dir, Method method);
};

}  // namespace prism
