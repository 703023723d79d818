// The libtorch twin of common/nn/conditional_unet1d.h (the Diffusion Policy's ConditionalUnet1D, issue 13),
// for training only. Module names follow Chi et al.'s PyTorch code, so named_parameters() equal the tensor
// names the Eigen engine loads (ExportSafetensors writes them):
//   diffusion_step_encoder = Sequential(Identity [the sinusoidal embedding, computed in forward], Linear, Mish, Linear)
//   down_modules.i = ModuleList(ResBlock, ResBlock, Downsample1d {conv} | Identity at the last level)
//   mid_modules = ModuleList(ResBlock, ResBlock)
//   up_modules.j = ModuleList(ResBlock, ResBlock, Upsample1d {conv})
//   final_conv = Sequential(Conv1dBlock, Conv1d(d0, A, 1))
//   ResBlock = {blocks = ModuleList(Conv1dBlock x 2), cond_encoder = Sequential(Mish, Linear), residual_conv}
//   Conv1dBlock = {block = Sequential(Conv1d, GroupNorm, Mish)}
// Tensors are PyTorch's (N, C, T). The Eigen engine's (C x T) column-major map of one sample has the memory of a
// contiguous (T, C) tensor, so a sample crosses between the two transposed (see the parity test).
#pragma once

#include <torch/torch.h>

#include "common/nn/conditional_unet1d.h"

namespace prism::train {

struct TorchConv1dBlockImpl : torch::nn::Module {
  TorchConv1dBlockImpl(int in, int out, int kernel, int groups);
  torch::Tensor forward(const torch::Tensor& x) { return block->forward(x); }
  torch::nn::Sequential block{nullptr};
};
TORCH_MODULE(TorchConv1dBlock);

struct TorchResBlockImpl : torch::nn::Module {
  TorchResBlockImpl(int in, int out, int cond, int kernel, int groups);
  // x (N, in, T), g (N, cond) -> (N, out, T).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& g);
  torch::nn::ModuleList blocks{nullptr};
  torch::nn::Sequential cond_encoder{nullptr};
  torch::nn::Conv1d residual_conv{nullptr};  // null when in == out (DP's Identity)
  int out_channels;
};
TORCH_MODULE(TorchResBlock);

struct TorchConditionalUnet1DImpl : torch::nn::Module {
  explicit TorchConditionalUnet1DImpl(const ConditionalUnet1DConfig& c);
  // x (N, A, T) noisy chunks, steps (N) diffusion steps (float), cond (N, cond_dim) -> eps (N, A, T).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& steps, const torch::Tensor& cond);
  ConditionalUnet1DConfig config;
  torch::nn::Sequential diffusion_step_encoder{nullptr};
  torch::nn::ModuleList down_modules{nullptr}, mid_modules{nullptr}, up_modules{nullptr};
  torch::nn::Sequential final_conv{nullptr};
};
TORCH_MODULE(TorchConditionalUnet1D);

// [sin(t f_j), cos(t f_j)], f_j = exp(-j log(10000) / (half - 1)): (N) -> (N, dim), as the Eigen SinusoidalEmbedding.
torch::Tensor SinusoidalEmbedding(const torch::Tensor& steps, int dim);

}  // namespace prism::train
