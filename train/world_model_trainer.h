// Training the JEPA world model on pixels (LeWM recipe, protocol.md section 3):
// teacher-forced next-embedding MSE over windows of frames B env steps apart,
// plus lambda * SIGReg on the batch's embeddings, AdamW, warm-up + cosine,
// gradient clipping, an episode-level train/val split, and the lowest
// validation-loss checkpoint exported to safetensors for the Eigen engine.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/nn/world_model.h"
#include "common/util/status.h"

namespace prism::train {

struct WorldModelTrainOptions {
  std::string data;        // training set (.h5)
  std::string out;         // wm.safetensors; <out stem>.csv and .png get the curves
  WorldModelConfig config;  // sizes; action_dim is taken from the data
  int epochs = 10;
  int steps_per_epoch = 0;  // 0: one pass over all training windows
  int batch = 64;           // windows per step
  int window = 6;           // frames per window: 5 predictions, the planning horizon H
  double lr = 1e-3;
  double weight_decay = 1e-3;
  double sigreg_lambda = 0.09;
  // Weight of an open-loop rollout loss over the window (0 = the plain LeWM recipe). The
  // planner scores 5-step open-loop rollouts, which teacher forcing alone never trains.
  double rollout_weight = 1.0;
  // Checkpoint rule: false = lowest validation prediction + rollout error; true = the whole validation
  // objective, SIGReg included (how the shipped models were chosen; the eval-mode SIGReg term is noisy).
  bool select_by_total = false;
  int sigreg_directions = 1024;
  int warmup_steps = 200;
  double grad_clip = 1.0;
  double val_fraction = 0.1;
  int val_windows = 1024;  // validation windows evaluated per epoch (a fixed subset)
  uint64_t seed = 0;
  int threads = 2;          // torch intra-op threads; runs are bit-reproducible at 1
  double max_minutes = 0;   // stop after this wall time (0 = no limit), keeping the best checkpoint
  bool progress = true;
};

// Returns a summary (losses per epoch, best epoch, wall time, parameter count).
StatusOr<nlohmann::json> TrainWorldModel(const WorldModelTrainOptions& options);

}  // namespace prism::train
