// ModelBundle: a model set loaded for planning, read-only and shared by every episode thread.
//
// A model set is a folder: wm.safetensors (the world model, always) and prior.safetensors (the prior head,
// for methods that use one). Workers name sets and digest their files (common/contract/model_ref.h).
#pragma once

#include <memory>
#include <string>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/util/status.h"

namespace prism {

struct ModelBundle {
  std::shared_ptr<const WorldModel> world_model;
  std::shared_ptr<const PriorHead> prior;  // null unless loaded with need_prior
  // Loads <dir>/wm.safetensors and, when `need_prior`, <dir>/prior.safetensors (strict, named errors).
  static StatusOr<ModelBundle> Load(const std::string& dir, bool need_prior);
};

}  // namespace prism
