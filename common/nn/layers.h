// Inference layers in Eigen, with PyTorch semantics and PyTorch parameter layout.
//
// Activations are column-major matrices of (features x batch): one column per
// sample (a candidate, an image), so a Linear layer over a batch is one GEMM,
// y = W x + b, with W stored as PyTorch's row-major [out, in].
// Feature maps of images are (channels x height*width) matrices, i.e. HWC memory.
//
// Layers hold parameters only; the caller provides output storage, so the plan
// loop allocates nothing once its buffers are sized.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace prism {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A named parameter tensor, for loading, saving and random initialisation.
struct ParamRef {
  std::string name;            // PyTorch state_dict name, e.g. "predictor.blocks.0.fc.weight"
  std::vector<int64_t> shape;  // PyTorch shape
  float* data;
  int64_t size;
};

struct Linear {
  RowMatrixXf weight;  // [out, in]
  Eigen::VectorXf bias;

  Linear() = default;
  Linear(int in, int out) : weight(out, in), bias(out) { weight.setZero(); bias.setZero(); }
  int in() const { return static_cast<int>(weight.cols()); }
  int out() const { return static_cast<int>(weight.rows()); }

  // y = W x + b for every column of x. y must be (out x batch).
  template <typename In, typename Out>
  void Forward(const In& x, Out&& y) const {
    y.noalias() = weight * x;
    y.colwise() += bias;
  }
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
  int64_t flops_per_sample() const { return 2ll * in() * out(); }
};

// A ParamRef over `data` with `shape` (size = the product of the dims): what every layer's Params() returns.
ParamRef MakeParamRef(const std::string& name, std::vector<int64_t> shape, float* data);

// Element-wise activations, in place. GELU is the exact erf form (PyTorch's default).
void GeluInPlace(Eigen::Ref<Eigen::MatrixXf> x);
void SiluInPlace(Eigen::Ref<Eigen::MatrixXf> x);
void ReluInPlace(Eigen::Ref<Eigen::MatrixXf> x);
// softplus(x) = log(1 + exp(x)), computed stably (PyTorch: linear above 20).
void SoftplusInPlace(Eigen::Ref<Eigen::MatrixXf> x);

enum class Activation { kGelu, kSilu, kRelu };
void ApplyInPlace(Activation a, Eigen::Ref<Eigen::MatrixXf> x);
// "gelu" | "silu" | "relu"; returns false on an unknown name.
bool ParseActivation(const std::string& name, Activation* out);
const char* ActivationName(Activation a);

// LayerNorm over the feature dimension of each column (biased variance, eps inside the sqrt).
struct LayerNorm {
  Eigen::VectorXf weight, bias;
  float eps = 1e-5f;
  explicit LayerNorm(int dim = 0) : weight(Eigen::VectorXf::Ones(dim)), bias(Eigen::VectorXf::Zero(dim)) {}
  void ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
};

// A LayerNorm followed by GELU, prepared for BiasLayerNormGeluInPlace: the norm's affine parameters are
// stored pre-scaled by 1/sqrt(2), so the fused kernel computes u = LN(x)/sqrt(2) directly and
// GELU = (1/sqrt 2) u (1 + erf(u)) without a multiply per element for erf's argument.
struct LayerNormGelu {
  Eigen::VectorXf weight_s, bias_s;  // LayerNorm weight and bias times 1/sqrt(2)
  float eps = 1e-5f;
  LayerNormGelu() = default;
  explicit LayerNormGelu(const LayerNorm& norm);
};

// x <- GELU(LayerNorm(x + bias)) per column: the predictor's hot path after its GEMM. Where a column is
// 8 to 16 SIMD packets (e.g. 128-256 rows with AVX-512), one pass per column with the column held in
// registers (bias, two-pass mean / variance, affine, GELU); otherwise the separate steps column by column.
// Agrees with LayerNorm::ForwardInPlace then GeluInPlace to float rounding (~1e-6; tests/nn/layers_test.cc).
void BiasLayerNormGeluInPlace(const Eigen::VectorXf& bias, const LayerNormGelu& norm, Eigen::Ref<Eigen::MatrixXf> x);

// BatchNorm in inference mode: y = (x - running_mean) / sqrt(running_var + eps) * weight + bias,
// per feature (rows of a (features x batch) matrix, or channels of a (C x HW) feature map).
// PyTorch's num_batches_tracked is not needed at inference and is not stored.
struct BatchNorm {
  Eigen::VectorXf weight, bias, running_mean, running_var;
  float eps = 1e-5f;
  explicit BatchNorm(int dim = 0)
      : weight(Eigen::VectorXf::Ones(dim)), bias(Eigen::VectorXf::Zero(dim)),
        running_mean(Eigen::VectorXf::Zero(dim)), running_var(Eigen::VectorXf::Ones(dim)) {}
  void ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
};

// 2-D convolution (cross-correlation, as PyTorch), square kernel, zero padding.
// Input: one image as a (in_channels x H*W) feature map; output (out_channels x OH*OW).
struct Conv2d {
  RowMatrixXf weight;  // [out, in*k*k], PyTorch's [out, in, k, k] flattened row-major
  Eigen::VectorXf bias;
  int in_channels = 0, out_channels = 0, kernel = 1, stride = 1, padding = 0;

  Conv2d() = default;
  Conv2d(int in, int out, int k, int s, int p);
  int OutSize(int size) const { return (size + 2 * padding - kernel) / stride + 1; }
  // `cols` is scratch for the im2col matrix (resized as needed).
  void Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, int height, int width, Eigen::MatrixXf* cols,
               Eigen::MatrixXf* y) const;
  void Params(const std::string& prefix, std::vector<ParamRef>* out);
  int64_t flops(int height, int width) const {
    return 2ll * out_channels * in_channels * kernel * kernel * OutSize(height) * OutSize(width);
  }
};

// Fills every parameter with PyTorch-like defaults from a seed: weights and biases
// uniform in +-1/sqrt(fan_in) (fan_in = the second dim times the kernel area),
// norm weights 1 and biases 0, running stats (0, 1).
void RandomInitParams(const std::vector<ParamRef>& params, uint64_t seed);

}  // namespace prism
