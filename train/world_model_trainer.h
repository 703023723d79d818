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
  // Stop after this wall time (0 = no limit). Checked after every step: a stop inside an epoch drops that epoch's
  // steps (nothing of it is validated, exported or checkpointed; --resume redoes it), a stop at an epoch's last step
  // keeps the epoch; either way the exported file, the curves and the checkpoint end at the same whole epoch.
  double max_minutes = 0;
  // Frames whose pixels may be in memory at once (0 = no limit). A larger set is read in
  // chunks: each epoch trains on a seeded random subset of the training episodes that fits
  // (read with HDF5 hyperslabs), and validation reads only its own episodes, so 1 M-frame sets
  // (12 GB of 64 px pixels) train in a few GB.
  int64_t max_frames_in_memory = 0;
  // Stop after this many whole epochs in this run (0 = no limit), checkpointed: a long training split
  // into pieces (e.g. one per session) with --resume.
  int stop_after_epochs = 0;
  // Also export every keep_every-th whole epoch (0 = none) as <out stem>.epoch<N>.safetensors, with the same
  // metadata as the best file (its provenance names the epoch): candidates a rule other than validation error
  // (e.g. planning success on training pairs) can choose among after the run. Not part of the run's identity:
  // a resumed run may change it, and snapshots already written stay.
  int keep_every = 0;
  // Continue from <out stem>.ckpt/ (model, optimiser, epoch, best, curves), written after every
  // epoch; the options must match. A resumed run is bit-identical to an uninterrupted one at one thread.
  bool resume = false;
  // Start from the weights of a trained wm.safetensors of the same config (every weight and BatchNorm statistic)
  // with a fresh optimiser and schedule: a longer training as a warm restart. The episode split stays the seed's
  // (so validation is the same windows as the run it continues), but the epochs' subsets and batches are drawn
  // from another stream than the uninitialised run's, so the continuation does not replay its batches.
  std::string init_from;
  bool progress = true;
};

// Returns a summary (losses per epoch, best epoch, wall time, parameter count).
StatusOr<nlohmann::json> TrainWorldModel(const WorldModelTrainOptions& options);

// BatchNorm recalibration of a trained world model: the encoder's BatchNorm layers
// normalise in eval mode (and in the Eigen engine, which folds them) with running
// averages that trail the weights during training. This re-estimates them as the
// plain average over `batches` training batches of the final weights, validates
// before and after on the same episode split and subset as train-wm (seed from the
// file's provenance), and writes the result with the input's metadata plus a
// "bn_recalibration" entry in the provenance. Weights other than the BatchNorm
// running statistics are unchanged.
struct RecalibrateOptions {
  std::string wm;    // input wm.safetensors
  std::string data;  // its training set (.h5)
  std::string out;   // output wm.safetensors (may equal wm)
  int batches = 100;
  int batch = 64;    // windows per batch (all their frames are encoded)
  int window = 6;
  int val_windows = 1024;
  double val_fraction = 0.1;
  int threads = 1;
};

// Returns {"before": {val_pred, val_sigreg, val_rollout}, "after": {...}, "batches", "seconds", "out"}.
StatusOr<nlohmann::json> RecalibrateWorldModel(const RecalibrateOptions& options);

}  // namespace prism::train
