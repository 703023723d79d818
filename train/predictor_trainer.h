// Stage 2 of the world model: the predictor and the action encoder trained alone on
// cached latents of a frozen encoder (DINO-WM's recipe), with large batches.
//
// Inputs: the stage-1 world model (`encoder`: its encoder + projector are frozen and
// encode every frame of every dataset once, with the Eigen engine, into a latent cache;
// its action scaler is kept), an optional `init` world model whose predictor and action
// encoder start the training (default: the encoder file's own), and one or more
// datasets (the expert set, then each aggregation round's planner set).
//
// A training window starts at a frame r of an episode with a full horizon after it
// (frames r + B .. r + H*B exist) and carries the predictor's history before it:
//   * real history (probability 1 - pad_probability): frames r - (h-1)B .. r, where a
//     frame before the episode's start is replaced by the episode's earliest frame on
//     that grid (the planner pads the same way);
//   * padded history: h copies of z_r, as the planner's first call of an episode sees.
// Losses over the H = `horizon` blocks: teacher-forced next-embedding MSE (each step
// from real embeddings) + rollout_weight * open-loop MSE (each step from the
// predictor's own outputs, the sequences the planner scores).
//
// Episodes are split per dataset into train/val by the same seeded episode shuffle as
// train-wm (train/episode_split.h); for the expert set pass the stage-1 seed (the
// default: the encoder file's provenance train_seed) so its validation episodes stay
// unseen. Checkpoint rule (fixed in advance, training-seed data only): the lowest
// validation teacher-forced + rollout error over the validation windows of all
// datasets, evaluated every eval_every steps.
//
// Weighting (`data_repeat`, one integer >= 1 per dataset, empty = all 1): the training windows
// of dataset i appear data_repeat[i] times in the list batches are drawn from, so a small set
// (e.g. the probe's executed plan-call candidates, one window per 26-frame episode) can be
// given a fixed share of every batch; validation windows are never repeated.
//
// Long runs: batch i is drawn from DeriveKey(seed, i), so a run is a pure function of
// its options (bit-reproducible at one thread) and --resume continues bit-identically
// from <out stem>.ckpt/ (model, optimiser, evaluation history), written at every
// evaluation. The output file is the whole world model (frozen encoder + trained
// predictor), loadable by the Eigen engine, with the provenance of both stages.
//
// A different predictor width (`predictor_hidden` > 0 and unlike the encoder file's), or
// `fresh_predictor` at any width: the predictor starts from libtorch's default initialisation
// drawn from torch::manual_seed(seed) (so the run stays a pure function of its options), the
// action encoder from the encoder file's (its shape does not depend on the width); `init`, if
// given, must have the new width (and is refused with fresh_predictor, which it would undo). The
// output's config carries the new width. fresh_predictor lets two widths be compared from the
// same kind of start (a width screen) instead of one starting from the encoder file's predictor.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::train {

struct PredictorTrainOptions {
  std::string encoder;            // stage-1 wm.safetensors (frozen encoder, scaler, sizes)
  std::string init;               // optional wm.safetensors whose predictor + action encoder start training
  int predictor_hidden = 0;       // > 0: this predictor width (a fresh predictor if it differs from the encoder file's)
  bool fresh_predictor = false;   // a fresh predictor even at the encoder file's width (header)
  std::vector<std::string> data;  // datasets (.h5); all must match the encoder's image size and action dim
  std::vector<int> data_repeat;   // per dataset, how often its training windows are listed (empty: once each; header)
  std::string out;                // output wm.safetensors; <stem>.csv/.png curves, <stem>.ckpt/ checkpoint
  std::string cache_dir;          // latent caches (default: <out's folder>/latents)
  int64_t windows = 20'000'000;   // training windows seen in total (steps = windows / batch)
  int batch = 1024;
  int horizon = 5;                // H blocks of open-loop rollout per window
  double lr = 1e-3;
  double weight_decay = 1e-3;
  int warmup_steps = 200;
  double grad_clip = 1.0;
  double rollout_weight = 1.0;
  double pad_probability = 0.5;   // share of windows with a padded history
  double val_fraction = 0.1;
  int val_windows = 4096;         // per dataset, a fixed subset
  int eval_every = 0;             // steps between evaluations/checkpoints (0: 20 per run)
  int64_t split_seed = -1;        // episode split seed (< 0: the encoder's provenance train_seed, else 0)
  uint64_t seed = 0;              // batch draws
  int threads = 2;
  bool resume = false;
  // Stop at the first evaluation after this wall time / after this many steps in this run (a checkpoint is
  // written first; --resume continues bit-identically). 0 = no limit.
  double max_minutes = 0;
  long stop_after_steps = 0;
  bool progress = true;
};

// Returns a summary: windows seen, windows/s, best step and its validation errors, per-dataset sizes,
// encoding rates, wall time, and whether it stopped for the time limit.
StatusOr<nlohmann::json> TrainPredictor(const PredictorTrainOptions& options);

}  // namespace prism::train
