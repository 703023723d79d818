#include "train/torch_unet1d.h"

#include <cmath>

namespace prism::train {
namespace nn = torch::nn;

// Downsample1d / Upsample1d hold their convolution as "conv", as in DP.
struct DownsampleImpl : nn::Module {
  explicit DownsampleImpl(int dim) : conv(register_module("conv", nn::Conv1d(nn::Conv1dOptions(dim, dim, 3).stride(2).padding(1)))) {}
  torch::Tensor forward(const torch::Tensor& x) { return conv->forward(x); }
  nn::Conv1d conv;
};
TORCH_MODULE(Downsample);
struct UpsampleImpl : nn::Module {
  explicit UpsampleImpl(int dim)
      : conv(register_module("conv", nn::ConvTranspose1d(nn::ConvTranspose1dOptions(dim, dim, 4).stride(2).padding(1)))) {}
  torch::Tensor forward(const torch::Tensor& x) { return conv->forward(x); }
  nn::ConvTranspose1d conv;
};
TORCH_MODULE(Upsample);

torch::Tensor SinusoidalEmbedding(const torch::Tensor& steps, int dim) {
  const int half = dim / 2;
  const double step = std::log(10000.0) / (half - 1);
  torch::Tensor f = torch::exp(torch::arange(half, steps.options().dtype(torch::kFloat32)) * -step);
  torch::Tensor arg = steps.to(torch::kFloat32).view({-1, 1}) * f.view({1, -1});
  return torch::cat({torch::sin(arg), torch::cos(arg)}, 1);
}

TorchConv1dBlockImpl::TorchConv1dBlockImpl(int in, int out, int kernel, int groups) {
  block = register_module("block", nn::Sequential(nn::Conv1d(nn::Conv1dOptions(in, out, kernel).padding(kernel / 2)),
                                                  nn::GroupNorm(nn::GroupNormOptions(groups, out)), nn::Mish()));
}

TorchResBlockImpl::TorchResBlockImpl(int in, int out, int cond, int kernel, int groups) : out_channels(out) {
  blocks = register_module("blocks", nn::ModuleList(TorchConv1dBlock(in, out, kernel, groups),
                                                    TorchConv1dBlock(out, out, kernel, groups)));
  cond_encoder = register_module("cond_encoder", nn::Sequential(nn::Mish(), nn::Linear(cond, 2 * out)));
  if (in != out) residual_conv = register_module("residual_conv", nn::Conv1d(nn::Conv1dOptions(in, out, 1)));
}

torch::Tensor TorchResBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& g) {
  torch::Tensor h = blocks[0]->as<TorchConv1dBlock>()->forward(x);
  torch::Tensor film = cond_encoder->forward(g).view({g.size(0), 2, out_channels, 1});
  h = film.select(1, 0) * h + film.select(1, 1);
  h = blocks[1]->as<TorchConv1dBlock>()->forward(h);
  return h + (residual_conv ? residual_conv->forward(x) : x);
}

TorchConditionalUnet1DImpl::TorchConditionalUnet1DImpl(const ConditionalUnet1DConfig& c) : config(c) {
  const int e = c.step_embed, g = e + c.cond_dim, k = c.kernel, n = static_cast<int>(c.down_dims.size());
  diffusion_step_encoder = register_module(
      "diffusion_step_encoder", nn::Sequential(nn::Identity(), nn::Linear(e, 4 * e), nn::Mish(), nn::Linear(4 * e, e)));
  std::vector<std::pair<int, int>> in_out;
  for (int i = 0; i < n; ++i) in_out.push_back({i == 0 ? c.action_dim : c.down_dims[i - 1], c.down_dims[i]});
  down_modules = register_module("down_modules", nn::ModuleList());
  for (int i = 0; i < n; ++i) {
    const auto [din, dout] = in_out[i];
    nn::ModuleList level(TorchResBlock(din, dout, g, k, c.groups), TorchResBlock(dout, dout, g, k, c.groups));
    if (i < n - 1) level->push_back(Downsample(dout));
    else level->push_back(nn::Identity());
    down_modules->push_back(level);
  }
  const int last = c.down_dims.back();
  mid_modules = register_module("mid_modules", nn::ModuleList(TorchResBlock(last, last, g, k, c.groups),
                                                              TorchResBlock(last, last, g, k, c.groups)));
  up_modules = register_module("up_modules", nn::ModuleList());
  for (int i = n - 1; i >= 1; --i) {
    const auto [din, dout] = in_out[i];
    up_modules->push_back(nn::ModuleList(TorchResBlock(2 * dout, din, g, k, c.groups),
                                         TorchResBlock(din, din, g, k, c.groups), Upsample(din)));
  }
  final_conv = register_module("final_conv", nn::Sequential(TorchConv1dBlock(c.down_dims[0], c.down_dims[0], k, c.groups),
                                                            nn::Conv1d(nn::Conv1dOptions(c.down_dims[0], c.action_dim, 1))));
}

torch::Tensor TorchConditionalUnet1DImpl::forward(const torch::Tensor& x, const torch::Tensor& steps,
                                                  const torch::Tensor& cond) {
  torch::Tensor s = diffusion_step_encoder->forward(SinusoidalEmbedding(steps, config.step_embed));
  torch::Tensor g = torch::cat({s, cond}, 1);
  torch::Tensor h = x;
  std::vector<torch::Tensor> skips;
  for (size_t i = 0; i < down_modules->size(); ++i) {
    nn::ModuleListImpl& level = *down_modules[i]->as<nn::ModuleList>();
    h = level[0]->as<TorchResBlock>()->forward(h, g);
    h = level[1]->as<TorchResBlock>()->forward(h, g);
    skips.push_back(h);
    if (auto* d = level[2]->as<Downsample>()) h = d->forward(h);
  }
  h = mid_modules[0]->as<TorchResBlock>()->forward(h, g);
  h = mid_modules[1]->as<TorchResBlock>()->forward(h, g);
  for (size_t i = 0; i < up_modules->size(); ++i) {
    nn::ModuleListImpl& level = *up_modules[i]->as<nn::ModuleList>();
    h = torch::cat({h, skips.back()}, 1);
    skips.pop_back();
    h = level[0]->as<TorchResBlock>()->forward(h, g);
    h = level[1]->as<TorchResBlock>()->forward(h, g);
    h = level[2]->as<Upsample>()->forward(h);
  }
  return final_conv->forward(h);
}

}  // namespace prism::train
