// Tiny random models for tests that need a world model and a prior head but not their quality: a one-layer
// encoder (4 channels), 8-dim embeddings, a 16-wide predictor and prior head, the default action layout (A = 2,
// block 5, horizon 5: PushT's layout). Weights come from `seed` (world model) and seed + 1 (prior).
#pragma once

#include <cstdint>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"

namespace prism {

struct TinyModels {
  WorldModel wm;
  PriorHead prior;
};

// `image_size` px observations; the world model takes `history` embeddings.
inline TinyModels MakeTinyModels(int image_size, int history, uint64_t seed = 1) {
  WorldModelConfig wc;
  wc.image_size = image_size;
  wc.embed_dim = 8;
  wc.encoder_channels = {4};
  wc.projector_hidden = 8;
  wc.predictor_hidden = 16;
  wc.history = history;
  PriorHeadConfig pc;
  pc.embed_dim = wc.embed_dim;
  pc.hidden = 16;
  return {*WorldModel::Random(wc, seed), *PriorHead::Random(pc, seed + 1)};
}

}  // namespace prism
