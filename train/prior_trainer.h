// Training the PRISM action-prior head exactly as the paper (protocol.md section 2):
// frozen-encoder features cached first (with the Eigen engine, i.e. the very
// features used at plan time), hindsight goals = each episode's final frame,
// targets = the next H*B expert actions normalised with the world model's scaler,
// beta-NLL (beta = 0.5), AdamW 3e-4 / 1e-4, batch 256, 50 epochs, 1,000-step
// warm-up + cosine to zero, episode-level 90:10 split, lowest val-NLL checkpoint.
//
// One labelled departure, off by default: goal_offset_max = N > 0 takes each sample's goal o frames
// ahead in its own episode instead (o uniform in [1, N], drawn once per sample from `seed`, clipped to the
// episode's final frame) -- the diffusion policy's hindsight goals (dp_trainer.h). For data whose episodes
// run on after the goal is met (Cube recipe v2: 200 steps of several placements), the final frame says little
// about the next H*B actions; the protocol's goal is 25 steps ahead. The validation set uses the same rule,
// so val NLLs of different goal rules are not comparable with each other.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "common/util/status.h"

namespace prism::train {

struct PriorTrainOptions {
  std::string data;  // training set (.h5), the same the world model was trained on
  std::string wm;    // wm.safetensors (frozen encoder + the action scaler)
  std::string out;   // prior.safetensors
  int horizon = 5;   // H (B comes from the world model)
  int hidden = 512;
  int epochs = 50;
  int batch = 256;
  double lr = 3e-4;
  double weight_decay = 1e-4;
  int warmup_steps = 1000;
  double beta = 0.5;
  double val_fraction = 0.1;
  uint64_t seed = 0;
  int goal_offset_max = 0;  // 0: goal = the episode's final frame (the paper); N > 0: o ~ U[1, N] frames ahead
  int threads = 2;
  bool progress = true;
};

StatusOr<nlohmann::json> TrainPrior(const PriorTrainOptions& options);

// The beta-NLL loss: mean of sg(sigma^(2 beta)) * ((a - mu)^2 / (2 sigma^2) + log sigma).
torch::Tensor BetaNll(const torch::Tensor& mu, const torch::Tensor& sigma, const torch::Tensor& target, double beta);

}  // namespace prism::train
