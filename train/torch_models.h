// libtorch twins of the Eigen inference models (common/nn/world_model.h,
// common/nn/prior_head.h), for training only. Module and parameter names are
// chosen so that named_parameters()/named_buffers() equal the tensor names the
// Eigen engine loads (docs/model-format.md); ExportSafetensors writes them.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>

#include "common/nn/prior_head.h"
#include "common/nn/safetensors.h"
#include "common/nn/world_model.h"

namespace prism::train {

// Encoder: convs/bns/fc, as in the Eigen encoder.
struct EncoderImpl : torch::nn::Module {
  explicit EncoderImpl(const WorldModelConfig& c);
  torch::Tensor forward(torch::Tensor images);  // (N, 3, P, P) normalised -> (N, D) before the projector
  torch::nn::ModuleList convs, bns;
  torch::nn::Linear fc{nullptr};
  Activation activation;
  EncoderPool pool;
  torch::Tensor grid;  // (S*S, 2): cell centres [u_j, u_i] for the spatial softmax (not a parameter or buffer)
};
TORCH_MODULE(Encoder);

struct PredictorBlockImpl : torch::nn::Module {
  PredictorBlockImpl(int in, int out);
  torch::nn::Linear fc{nullptr};
  torch::nn::LayerNorm norm{nullptr};
};
TORCH_MODULE(PredictorBlock);

struct PredictorImpl : torch::nn::Module {
  explicit PredictorImpl(const WorldModelConfig& c);
  // history: (N, h*D) oldest first; action_embedding: (N, E) -> z_{t+1} (N, D).
  torch::Tensor forward(torch::Tensor history, torch::Tensor action_embedding);
  torch::nn::ModuleList blocks;
  torch::nn::Linear out{nullptr};
  int embed_dim;
};
TORCH_MODULE(Predictor);

struct TorchWorldModelImpl : torch::nn::Module {
  explicit TorchWorldModelImpl(const WorldModelConfig& c);
  // uint8 (N, P, P, 3) HWC images -> normalised float (N, 3, P, P).
  static torch::Tensor Preprocess(const torch::Tensor& pixels);
  torch::Tensor Encode(const torch::Tensor& images);           // normalised images -> z (N, D)
  torch::Tensor EncodeActions(const torch::Tensor& blocks);    // (N, B*A) -> (N, E)
  // One predictor step: history (N, h*D), action block (N, B*A) -> z_{t+1} (N, D).
  torch::Tensor Step(const torch::Tensor& history, const torch::Tensor& block);
  // Rolls candidates (N, H*B*A) from history (N, h*D), returns the final z (N, D).
  torch::Tensor Rollout(const torch::Tensor& history, const torch::Tensor& plan);

  WorldModelConfig config;
  Encoder encoder{nullptr};
  torch::nn::Sequential projector{nullptr};
  torch::nn::Sequential action_encoder{nullptr};
  Predictor predictor{nullptr};
};
TORCH_MODULE(TorchWorldModel);

struct TorchPriorHeadImpl : torch::nn::Module {
  explicit TorchPriorHeadImpl(const PriorHeadConfig& c);
  // [z ; z_goal] (N, 2D) -> (mu, sigma), each (N, H*B*A); sigma = softplus + sigma_min.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& z, const torch::Tensor& z_goal);
  PriorHeadConfig config;
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(TorchPriorHead);

// Writes every parameter and buffer (except BatchNorm's num_batches_tracked) as F32
// safetensors with the given metadata.
Status ExportSafetensors(const torch::nn::Module& module, const std::string& path,
                         const std::map<std::string, std::string>& metadata);

// The inverse of ExportSafetensors: copies every parameter and buffer of `module`
// (except num_batches_tracked) from the file, by name; a missing tensor or a shape
// that differs is an error naming it.
Status ImportSafetensors(torch::nn::Module& module, const SafetensorsFile& file);

// Re-estimates every BatchNorm layer's running mean and variance of `module` as the
// plain average over the batches `forward` runs (momentum unset, stats reset first),
// in training mode without gradients; leaves the module in eval mode. Afterwards the
// eval-mode network normalises with statistics of its final weights rather than an
// exponential average that lags behind them.
void RecalibrateBatchNorm(torch::nn::Module& module, int batches, const std::function<void(int)>& forward);

}  // namespace prism::train
