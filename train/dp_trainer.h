// Training the goal-conditioned Diffusion Policy of issue 13 (method `dp`) on cached embeddings of the
// frozen world model, in libtorch.
//
// Data. Every frame of the training set is encoded once by the frozen world model (the Eigen engine, the
// planner's very embeddings; cached like train-predictor's latents). A sample is a frame t of an episode
// with at least one valid action after it:
//   condition  [z_t ; z_g], g = min(t + o, last frame) with the goal offset o uniform in [1, goal_offset],
//              drawn afresh for every sample of every batch ("matched goal sampling": the protocol's goal is
//              goal_offset steps ahead at the first call and nearer at later ones);
//   target     the expert's actions t .. t + horizon - 1, the episode's last action repeated past its end
//              (DP's edge padding), normalised per dimension to [-1, 1] by the training episodes' min/max.
// Episodes are split train/val by train/episode_split.h with `split_seed` (default: the world model's
// training seed, so the world model's validation episodes stay unseen here too).
//
// Objective: DDPM epsilon prediction, squared-cosine schedule with train_steps = 100 (ddim_sampler.h):
//   loss = || eps - UNet(sqrt(a_k) x0 + sqrt(1 - a_k) eps, k, c) ||^2, k uniform in [0, 100), eps ~ N(0, I);
// AdamW (lr 3e-4, betas 0.95/0.999, weight decay 1e-6), warm-up + cosine, EMA of the weights with DP's
// schedule decay = min(0.9999, 1 - (1 + step)^-0.75). Batch i is drawn from DeriveKey(seed, i) and the noise
// from a generator seeded the same way, so --resume continues the same run.
//
// Checkpoint rule (fixed in advance, training-seed data only): the EMA weights with the lowest validation
// denoising loss (fixed validation samples, goal offsets, steps and noise), evaluated every eval_every steps.
// Also reported, not used to choose: the validation action MSE of a full 10-step DDIM sample at the goal
// offset exactly (normalised units, first `execute` steps).
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "common/nn/diffusion_policy.h"
#include "common/util/status.h"
#include "train/torch_unet1d.h"

namespace prism::train {

struct DpTrainOptions {
  std::string data;       // expert training set (.h5), the one the world model was trained on
  std::string wm;         // wm.safetensors (frozen encoder)
  std::string out;        // dp.safetensors; <stem>.csv/.png curves, <stem>.ckpt/ checkpoint
  std::string cache_dir;  // latent caches (default: <out folder>/latents)
  // unet sizes; embed_dim and cond_dim are set from the world model. execute 8: chosen on training-set pairs
  // (docs/MODELS.md, "Diffusion Policy"), DP's own setting (8 of 16).
  DiffusionPolicyConfig config = [] {
    DiffusionPolicyConfig c;
    c.execute = 8;
    return c;
  }();
  int goal_offset = 25;
  // 20,000 steps of 64 (1.28 M samples, the budget of the first recipe's 5,000 x 256): Cube v1 validation
  // denoising loss 0.097 -> 0.075 at the same samples (docs/MODELS.md).
  long steps = 20000;
  int batch = 64;
  double lr = 3e-4;
  double weight_decay = 1e-6;
  int warmup_steps = 500;
  double val_fraction = 0.1;
  int val_samples = 2048;
  int val_sample_chunks = 256;  // DDIM samples for the reported action MSE
  int eval_every = 0;           // 0: 20 evaluations per run
  int64_t split_seed = -1;      // < 0: the world model's provenance train_seed (else 0)
  uint64_t seed = 0;
  int threads = 2;
  bool resume = false;
  double max_minutes = 0;  // stop at the first evaluation after this wall time (checkpoint first)
  bool progress = true;
};

StatusOr<nlohmann::json> TrainDiffusionPolicy(const DpTrainOptions& options);

// The DDIM sample of ddim_sampler.h in libtorch, batched: x_T (N, A, T) given, cond (N, cond_dim).
torch::Tensor DdimSampleTorch(TorchConditionalUnet1D& model, const torch::Tensor& cond, torch::Tensor x, int train_steps,
                              int steps);

}  // namespace prism::train
