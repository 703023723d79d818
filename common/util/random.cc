#include "common/util/random.h"

#include <Eigen/Core>
#include <cmath>
#include <numbers>

namespace prism {

uint64_t DeriveKey(std::initializer_list<uint64_t> parts) {
  uint64_t h = 0x243F6A8885A308D3ull;  // pi's fraction: an arbitrary non-zero start
  for (uint64_t p : parts) h = Mix64(h ^ Mix64(p + 0x632BE59BD9B4E019ull));
  return h;
}

void FillUniform(uint64_t key, float* out, size_t n) {
  constexpr float kInv24 = 1.0f / 16777216.0f;  // 2^-24
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<float>(CounterBits(key, i) >> 40) * kInv24;
}

void FillStandardNormal(uint64_t key, float* out, size_t n, float* scratch) {
  if (n == 0) return;
  // Each 64-bit word gives two 24-bit uniforms: u1 in (0, 1] (so log is finite), u2 in [0, 1).
  const size_t pairs = (n + 1) / 2;
  float* u1 = scratch;
  float* u2 = out;  // out has >= pairs floats; overwritten below
  constexpr float kInv24 = 1.0f / 16777216.0f;
  for (size_t i = 0; i < pairs; ++i) {
    const uint64_t b = CounterBits(key, i);
    u1[i] = static_cast<float>((b >> 40) + 1) * kInv24;
    u2[i] = static_cast<float>((b >> 8) & 0xFFFFFFull) * kInv24;
  }
  using Arr = Eigen::Map<Eigen::ArrayXf>;
  Arr a1(u1, static_cast<Eigen::Index>(pairs));
  Arr a2(u2, static_cast<Eigen::Index>(pairs));
  // r = sqrt(-2 ln u1), theta = 2 pi u2. Store r in scratch, theta in scratch[pairs..] is not
  // available, so compute sin into the second half of out first, then cos into the first half.
  a1 = (-2.0f * a1.log()).sqrt();
  a2 *= 2.0f * std::numbers::pi_v<float>;
  // out[0..pairs) currently holds theta. Write r*sin(theta) to out[pairs..n) then r*cos in place.
  const size_t second = n - pairs;  // pairs or pairs - 1
  if (second > 0) {
    Eigen::Map<Eigen::ArrayXf> hi(out + pairs, static_cast<Eigen::Index>(second));
    hi = a1.head(static_cast<Eigen::Index>(second)) * a2.head(static_cast<Eigen::Index>(second)).sin();
  }
  a2 = a1 * a2.cos();
}

}  // namespace prism
