#include "common/nn/layers_1d.h"

#include <cmath>

namespace prism {
Conv1d::Conv1d(int in, int out, int k, int s, int p)
    : weight(RowMatrixXf::Zero(out, static_cast<Eigen::Index>(in) * k)), bias(Eigen::VectorXf::Zero(out)),
      in_channels(in), out_channels(out), kernel(k), stride(s), padding(p) {}

void Conv1d::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols, Eigen::MatrixXf* y) const {
  const int t_in = static_cast<int>(x.cols()), t_out = OutLength(t_in);
  cols->resize(static_cast<Eigen::Index>(in_channels) * kernel, t_out);
  // im2col: row (i, k) matches PyTorch's weight flattening; column = output step.
  for (int t = 0; t < t_out; ++t) {
    float* dst = cols->col(t).data();
    for (int i = 0; i < in_channels; ++i)
      for (int k = 0; k < kernel; ++k) {
        const int s = t * stride - padding + k;
        *dst++ = (s >= 0 && s < t_in) ? x(i, s) : 0.0f;
      }
  }
  y->resize(out_channels, t_out);
  y->noalias() = weight * (*cols);
  y->colwise() += bias;
}

void Conv1d::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {out_channels, in_channels, kernel}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

ConvTranspose1d::ConvTranspose1d(int in, int out, int k, int s, int p)
    : weight(RowMatrixXf::Zero(in, static_cast<Eigen::Index>(out) * k)), bias(Eigen::VectorXf::Zero(out)),
      in_channels(in), out_channels(out), kernel(k), stride(s), padding(p) {}

void ConvTranspose1d::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols,
                              Eigen::MatrixXf* y) const {
  const int t_in = static_cast<int>(x.cols()), t_out = OutLength(t_in);
  // One GEMM: cols[(o, k), t] = sum_i W[i, (o, k)] x[i, t]; then col2im scatters (o, k, t) to t*stride - padding + k.
  cols->resize(static_cast<Eigen::Index>(out_channels) * kernel, t_in);
  cols->noalias() = weight.transpose() * x;
  y->resize(out_channels, t_out);
  y->setZero();
  for (int t = 0; t < t_in; ++t)
    for (int o = 0; o < out_channels; ++o)
      for (int k = 0; k < kernel; ++k) {
        const int s = t * stride - padding + k;
        if (s >= 0 && s < t_out) (*y)(o, s) += (*cols)(static_cast<Eigen::Index>(o) * kernel + k, t);
      }
  y->colwise() += bias;
}

void ConvTranspose1d::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {in_channels, out_channels, kernel}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

void GroupNorm::ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const {
  const Eigen::Index c = x.rows(), per = c / groups;
  for (int g = 0; g < groups; ++g) {
    auto block = x.middleRows(g * per, per);
    const double n = static_cast<double>(block.size());
    const double mean = block.cast<double>().sum() / n;
    const double var = (block.cast<double>().array() - mean).square().sum() / n;
    const float inv = static_cast<float>(1.0 / std::sqrt(var + eps));
    block.array() = (block.array() - static_cast<float>(mean)) * inv;
  }
  x.array().colwise() *= weight.array();
  x.array().colwise() += bias.array();
}

void GroupNorm::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {weight.size()}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

void MishInPlace(Eigen::Ref<Eigen::MatrixXf> x) {
  auto a = x.array();
  a = a * (a > 20.0f).select(a, a.exp().log1p()).tanh();
}

void FilmInPlace(const Eigen::Ref<const Eigen::VectorXf>& scale, const Eigen::Ref<const Eigen::VectorXf>& bias,
                 Eigen::Ref<Eigen::MatrixXf> x) {
  x.array().colwise() *= scale.array();
  x.array().colwise() += bias.array();
}

void SinusoidalEmbedding(float t, int dim, Eigen::VectorXf* out) {
  const int half = dim / 2;
  const double step = std::log(10000.0) / (half - 1);
  out->resize(dim);
  for (int j = 0; j < half; ++j) {
    const float arg = t * static_cast<float>(std::exp(-step * j));
    (*out)[j] = std::sin(arg);
    (*out)[half + j] = std::cos(arg);
  }
}

}  // namespace prism
