// 1-D inference layers for sequence models over action chunks (the Diffusion Policy's conditional
// UNet1D, issue 13), with PyTorch semantics and parameter layout.
//
// A sequence is one sample's (channels x T) feature map, column t = time step t (the transpose of
// PyTorch's (C, T) tensor in memory, the same convention as Conv2d's (C x H*W) maps in layers.h),
// so a convolution is one GEMM over an im2col matrix. Callers own output and scratch storage;
// after the first call with given sizes nothing is allocated.
//
//   Conv1d           y[o, t] = b[o] + sum_{i, k} W[o, i, k] x[i, t*stride + k - padding]  (zero padding)
//   ConvTranspose1d  y[o, t*stride - padding + k] += W[i, o, k] x[i, t];  y += b
//                    output length (T - 1) * stride - 2 * padding + kernel (output_padding 0)
//   GroupNorm        per group of C/G channels over all T: (x - mean) / sqrt(var + eps), biased
//                    variance, then per-channel weight and bias (PyTorch nn.GroupNorm)
//   Mish             x * tanh(softplus(x)), softplus linear above 20 (PyTorch)
//   FiLM             x[c, :] <- scale[c] * x[c, :] + bias[c]  (Perez et al. 2018; DP's conditioning)
//   SinusoidalEmbedding  [sin(t f_j), cos(t f_j)], f_j = exp(-j log(10000) / (half - 1)), j < half = dim / 2
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/nn/layers.h"

namespace prism {

struct Conv1d {
  RowMatrixXf weight;  // [out, in * k], PyTorch's [out, in, k] flattened row-major
  Eigen::VectorXf bias;
  int in_channels = 0, out_channels = 0, kernel = 1, stride = 1, padding = 0;

  Conv1d() = default;
  Conv1d(int in, int out, int k, int s = 1, int p = 0);
  int OutLength(int t) const { return (t + 2 * padding - kernel) / stride + 1; }
  // x: (in x T); y: (out x OutLength(T)); cols: im2col scratch.
  void Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols, Eigen::MatrixXf* y) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
};

struct ConvTranspose1d {
  RowMatrixXf weight;  // [in, out * k], PyTorch's [in, out, k] flattened row-major
  Eigen::VectorXf bias;
  int in_channels = 0, out_channels = 0, kernel = 1, stride = 1, padding = 0;

  ConvTranspose1d() = default;
  ConvTranspose1d(int in, int out, int k, int s = 1, int p = 0);
  int OutLength(int t) const { return (t - 1) * stride - 2 * padding + kernel; }
  // x: (in x T); y: (out x OutLength(T)); cols: (out * k x T) scratch.
  void Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols, Eigen::MatrixXf* y) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
};

struct GroupNorm {
  Eigen::VectorXf weight, bias;
  int groups = 1;
  float eps = 1e-5f;
  GroupNorm() = default;
  GroupNorm(int groups, int channels)
      : weight(Eigen::VectorXf::Ones(channels)), bias(Eigen::VectorXf::Zero(channels)), groups(groups) {}
  // x: (channels x T), channels divisible by groups.
  void ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
};

void MishInPlace(Eigen::Ref<Eigen::MatrixXf> x);

// x: (channels x T); scale and bias: channels values each.
void FilmInPlace(const Eigen::Ref<const Eigen::VectorXf>& scale, const Eigen::Ref<const Eigen::VectorXf>& bias,
                 Eigen::Ref<Eigen::MatrixXf> x);

// The diffusion step's embedding (dim even, >= 4), written into out (dim values).
void SinusoidalEmbedding(float t, int dim, Eigen::VectorXf* out);

}  // namespace prism
