#include "common/nn/layers.h"

#include <unsupported/Eigen/SpecialFunctions>

#include <cmath>
#include <cstring>

#include "common/util/random.h"

namespace prism {

ParamRef MakeParamRef(const std::string& name, std::vector<int64_t> shape, float* data) {
  int64_t size = 1;
  for (int64_t d : shape) size *= d;
  return ParamRef{name, std::move(shape), data, size};
}

namespace {
bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

void Linear::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {weight.rows(), weight.cols()}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

namespace {

// GELU(x) = x Phi(x) = 0.5 x (1 + erf(x / sqrt 2)), the exact erf form (PyTorch's default, not the tanh
// approximation). erf is Eigen's packet rational approximation (generic_fast_erf_float: a degree-13/8
// rational function on [-4, 4], +-1 beyond), called on packets directly because Eigen 3.4's erf()
// expression runs scalar on this build. |GELU error| <= 1e-6 over [-6, 6] against double precision
// (tests/nn/layers_test.cc), about 2 float ulps of the largest inputs; it replaced an Abramowitz & Stegun
// 7.1.26 form (exp + division, 4e-7) at half the cost (docs/performance.md).
// Fixed-size chunks keep every element on the same vector path (no scalar tail),
// so results never depend on buffer alignment or length.
constexpr int kGeluChunk = 64;

void GeluChunkInPlace(float* data) {
  using Eigen::internal::padd;
  using Eigen::internal::pmul;
  using Eigen::internal::pset1;
  using P = Eigen::internal::packet_traits<float>::type;
  constexpr int kLanes = Eigen::internal::packet_traits<float>::size;
  static_assert(kGeluChunk % kLanes == 0);
  const P half = pset1<P>(0.5f), one = pset1<P>(1.0f), rsqrt2 = pset1<P>(static_cast<float>(M_SQRT1_2));
  for (int i = 0; i < kGeluChunk; i += kLanes) {
    const P x = Eigen::internal::ploadu<P>(data + i);
    const P erf = Eigen::internal::generic_fast_erf_float(pmul(x, rsqrt2));
    Eigen::internal::pstoreu(data + i, pmul(pmul(half, x), padd(one, erf)));
  }
}

void GeluContiguous(float* data, Eigen::Index n) {
  Eigen::Index i = 0;
  for (; i + kGeluChunk <= n; i += kGeluChunk) GeluChunkInPlace(data + i);
  if (i < n) {
    alignas(64) float tail[kGeluChunk] = {};
    std::memcpy(tail, data + i, static_cast<size_t>(n - i) * sizeof(float));
    GeluChunkInPlace(tail);
    std::memcpy(data + i, tail, static_cast<size_t>(n - i) * sizeof(float));
  }
}

}  // namespace

void GeluInPlace(Eigen::Ref<Eigen::MatrixXf> x) {
  if (x.outerStride() == x.rows()) {
    GeluContiguous(x.data(), x.size());
  } else {
    for (Eigen::Index c = 0; c < x.cols(); ++c) GeluContiguous(x.col(c).data(), x.rows());
  }
}

void SiluInPlace(Eigen::Ref<Eigen::MatrixXf> x) {
  auto a = x.array();
  a = a / (1.0f + (-a).exp());
}

void ReluInPlace(Eigen::Ref<Eigen::MatrixXf> x) { x = x.cwiseMax(0.0f); }

void SoftplusInPlace(Eigen::Ref<Eigen::MatrixXf> x) {
  auto a = x.array();
  a = (a > 20.0f).select(a, a.exp().log1p());
}

void ApplyInPlace(Activation act, Eigen::Ref<Eigen::MatrixXf> x) {
  switch (act) {
    case Activation::kGelu: GeluInPlace(x); return;
    case Activation::kSilu: SiluInPlace(x); return;
    case Activation::kRelu: ReluInPlace(x); return;
  }
}

bool ParseActivation(const std::string& name, Activation* out) {
  if (name == "gelu") *out = Activation::kGelu;
  else if (name == "silu") *out = Activation::kSilu;
  else if (name == "relu") *out = Activation::kRelu;
  else return false;
  return true;
}

const char* ActivationName(Activation a) {
  switch (a) {
    case Activation::kGelu: return "gelu";
    case Activation::kSilu: return "silu";
    case Activation::kRelu: return "relu";
  }
  return "unknown";
}

void LayerNorm::ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const {
  const float inv_n = 1.0f / static_cast<float>(x.rows());
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    auto col = x.col(c).array();
    const float mean = col.sum() * inv_n;
    col -= mean;
    const float var = col.square().sum() * inv_n;
    col = col * (1.0f / std::sqrt(var + eps)) * weight.array() + bias.array();
  }
}

LayerNormGelu::LayerNormGelu(const LayerNorm& norm)
    : weight_s(norm.weight * static_cast<float>(M_SQRT1_2)),
      bias_s(norm.bias * static_cast<float>(M_SQRT1_2)),
      eps(norm.eps) {}

namespace {

using Packet = Eigen::internal::packet_traits<float>::type;
constexpr int kPacketLanes = Eigen::internal::packet_traits<float>::size;

// GELU from u = y / sqrt(2): (1/sqrt 2) u (1 + erf(u)) = 0.5 y (1 + erf(y / sqrt 2)).
inline Packet GeluOfScaled(const Packet& u) {
  using namespace Eigen::internal;
  const Packet hu = pmul(pset1<Packet>(static_cast<float>(M_SQRT1_2)), u);
  return pmadd(hu, generic_fast_erf_float(u), hu);
}

// One column of kPackets packets, held in registers: bias, mean, centred variance (two passes over the
// registers, as LayerNorm::ForwardInPlace), affine (pre-scaled), GELU. Four partial sums per reduction.
template <int kPackets>
void BiasLayerNormGeluColumns(const float* bias, const LayerNormGelu& norm, float* x, Eigen::Index cols,
                              Eigen::Index stride) {
  using namespace Eigen::internal;
  static_assert(kPackets % 4 == 0);
  const float inv_n = 1.0f / static_cast<float>(kPackets * kPacketLanes);
  const float* w = norm.weight_s.data();
  const float* b = norm.bias_s.data();
  for (Eigen::Index c = 0; c < cols; ++c) {
    float* col = x + c * stride;
    Packet v[kPackets];
    for (int i = 0; i < kPackets; ++i) v[i] = padd(ploadu<Packet>(col + i * kPacketLanes), ploadu<Packet>(bias + i * kPacketLanes));
    Packet s[4] = {v[0], v[1], v[2], v[3]};
    for (int i = 4; i < kPackets; i += 4)
      for (int j = 0; j < 4; ++j) s[j] = padd(s[j], v[i + j]);
    const Packet mean = pset1<Packet>(predux(padd(padd(s[0], s[1]), padd(s[2], s[3]))) * inv_n);
    for (int i = 0; i < kPackets; ++i) v[i] = psub(v[i], mean);
    for (int j = 0; j < 4; ++j) s[j] = pmul(v[j], v[j]);
    for (int i = 4; i < kPackets; i += 4)
      for (int j = 0; j < 4; ++j) s[j] = pmadd(v[i + j], v[i + j], s[j]);
    const float var = predux(padd(padd(s[0], s[1]), padd(s[2], s[3]))) * inv_n;
    const Packet scale = pset1<Packet>(1.0f / std::sqrt(var + norm.eps));
    for (int i = 0; i < kPackets; ++i) {
      const Packet u = pmadd(pmul(v[i], scale), ploadu<Packet>(w + i * kPacketLanes), ploadu<Packet>(b + i * kPacketLanes));
      pstoreu(col + i * kPacketLanes, GeluOfScaled(u));
    }
  }
}

// GeluOfScaled over n contiguous values, in whole packets (a zero-padded copy for the tail, as GeluContiguous).
void GeluOfScaledContiguous(float* data, Eigen::Index n) {
  using namespace Eigen::internal;
  Eigen::Index i = 0;
  for (; i + kPacketLanes <= n; i += kPacketLanes) pstoreu(data + i, GeluOfScaled(ploadu<Packet>(data + i)));
  if (i < n) {
    alignas(64) float tail[kPacketLanes] = {};
    std::memcpy(tail, data + i, static_cast<size_t>(n - i) * sizeof(float));
    pstoreu(tail, GeluOfScaled(ploadu<Packet>(tail)));
    std::memcpy(data + i, tail, static_cast<size_t>(n - i) * sizeof(float));
  }
}

}  // namespace

void BiasLayerNormGeluInPlace(const Eigen::VectorXf& bias, const LayerNormGelu& norm, Eigen::Ref<Eigen::MatrixXf> x) {
  const Eigen::Index rows = x.rows();
  if (rows % kPacketLanes == 0) {
    switch (rows / kPacketLanes) {
      case 8: return BiasLayerNormGeluColumns<8>(bias.data(), norm, x.data(), x.cols(), x.outerStride());
      case 12: return BiasLayerNormGeluColumns<12>(bias.data(), norm, x.data(), x.cols(), x.outerStride());
      case 16: return BiasLayerNormGeluColumns<16>(bias.data(), norm, x.data(), x.cols(), x.outerStride());
      default: break;
    }
  }
  // Other sizes: the separate steps per column (the column stays in L1), GELU of the pre-scaled values.
  const float inv_n = 1.0f / static_cast<float>(rows);
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    auto col = x.col(c).array();
    col += bias.array();
    const float mean = col.sum() * inv_n;
    col -= mean;
    const float var = col.square().sum() * inv_n;
    col = col * (1.0f / std::sqrt(var + norm.eps)) * norm.weight_s.array() + norm.bias_s.array();
    GeluOfScaledContiguous(x.col(c).data(), rows);
  }
}

void LayerNorm::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {weight.size()}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

void BatchNorm::ForwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const {
  const Eigen::ArrayXf scale = weight.array() / (running_var.array() + eps).sqrt();
  const Eigen::ArrayXf shift = bias.array() - running_mean.array() * scale;
  x.array().colwise() *= scale;
  x.array().colwise() += shift;
}

void BatchNorm::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {weight.size()}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
  out->push_back(MakeParamRef(prefix + ".running_mean", {running_mean.size()}, running_mean.data()));
  out->push_back(MakeParamRef(prefix + ".running_var", {running_var.size()}, running_var.data()));
}

Conv2d::Conv2d(int in, int out, int k, int s, int p)
    : weight(out, in * k * k), bias(out), in_channels(in), out_channels(out), kernel(k), stride(s), padding(p) {
  weight.setZero();
  bias.setZero();
}

void Conv2d::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, int height, int width, Eigen::MatrixXf* cols,
                     Eigen::MatrixXf* y) const {
  const int oh = OutSize(height), ow = OutSize(width);
  cols->resize(static_cast<Eigen::Index>(in_channels) * kernel * kernel, static_cast<Eigen::Index>(oh) * ow);
  // im2col: row (c, ky, kx) matches PyTorch's weight flattening; column = output pixel.
  for (int oy = 0; oy < oh; ++oy) {
    for (int ox = 0; ox < ow; ++ox) {
      float* dst = cols->col(static_cast<Eigen::Index>(oy) * ow + ox).data();
      for (int c = 0; c < in_channels; ++c) {
        for (int ky = 0; ky < kernel; ++ky) {
          const int iy = oy * stride - padding + ky;
          for (int kx = 0; kx < kernel; ++kx) {
            const int ix = ox * stride - padding + kx;
            const bool inside = iy >= 0 && iy < height && ix >= 0 && ix < width;
            *dst++ = inside ? x(c, static_cast<Eigen::Index>(iy) * width + ix) : 0.0f;
          }
        }
      }
    }
  }
  y->resize(out_channels, static_cast<Eigen::Index>(oh) * ow);
  y->noalias() = weight * (*cols);
  y->colwise() += bias;
}

void Conv2d::Params(const std::string& prefix, std::vector<ParamRef>* out) {
  out->push_back(MakeParamRef(prefix + ".weight", {out_channels, in_channels, kernel, kernel}, weight.data()));
  out->push_back(MakeParamRef(prefix + ".bias", {bias.size()}, bias.data()));
}

void RandomInitParams(const std::vector<ParamRef>& params, uint64_t seed) {
  for (size_t p = 0; p < params.size(); ++p) {
    const ParamRef& r = params[p];
    const uint64_t key = DeriveKey({seed, p});
    Eigen::Map<Eigen::VectorXf> v(r.data, r.size);
    if (EndsWith(r.name, "running_var")) { v.setOnes(); continue; }
    if (EndsWith(r.name, "running_mean")) { v.setZero(); continue; }
    const bool is_norm = r.shape.size() == 1 && (r.name.find("norm") != std::string::npos ||
                                                 r.name.find("bn") != std::string::npos);
    if (is_norm) {
      if (EndsWith(r.name, "weight")) v.setOnes(); else v.setZero();
      continue;
    }
    // fan_in: weights [out, in, ...] -> in * kernel area; a bias shares its weight's fan_in,
    // which is the previous param's.
    int64_t fan_in = 1;
    const ParamRef& w = (r.shape.size() >= 2 || p == 0) ? r : params[p - 1];
    for (size_t d = 1; d < w.shape.size(); ++d) fan_in *= w.shape[d];
    const float bound = 1.0f / std::sqrt(static_cast<float>(std::max<int64_t>(fan_in, 1)));
    FillUniform(key, r.data, static_cast<size_t>(r.size));
    v.array() = (v.array() * 2.0f - 1.0f) * bound;
  }
}

}  // namespace prism
