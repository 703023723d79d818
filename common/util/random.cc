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

void FillStandardNormal(uint64_t key, float* out, size_t n, NormalScratch* scratch) {
  if (n == 0) return;
  // Word i gives two 24-bit uniforms: u1 in (0, 1] (so log is finite) and u2 in [0, 1);
  // outputs 2i and 2i + 1 are r cos(theta) and r sin(theta).
  const size_t pairs = (n + 1) / 2;
  constexpr size_t kPad = 16;  // a multiple of every SIMD packet size: no scalar tail
  const Eigen::Index padded = static_cast<Eigen::Index>((pairs + kPad - 1) / kPad * kPad);
  NormalScratch& s = *scratch;
  if (s.radius.size() != padded) {
    s.radius.resize(padded);
    s.angle.resize(padded);
    s.cosine.resize(padded);
    s.sine.resize(padded);
  }
  constexpr float kInv24 = 1.0f / 16777216.0f;  // 2^-24
  for (Eigen::Index i = 0; i < padded; ++i) {
    const uint64_t b = CounterBits(key, static_cast<uint64_t>(i));
    s.radius[i] = static_cast<float>((b >> 40) + 1) * kInv24;
    s.angle[i] = static_cast<float>((b >> 8) & 0xFFFFFFull) * kInv24;
  }
  s.radius = (-2.0f * s.radius.log()).sqrt();
  s.angle *= 2.0f * std::numbers::pi_v<float>;
  s.cosine = s.radius * s.angle.cos();
  s.sine = s.radius * s.angle.sin();
  for (size_t i = 0; i < n / 2; ++i) {
    out[2 * i] = s.cosine[static_cast<Eigen::Index>(i)];
    out[2 * i + 1] = s.sine[static_cast<Eigen::Index>(i)];
  }
  if (n % 2) out[n - 1] = s.cosine[static_cast<Eigen::Index>(n / 2)];
}

}  // namespace prism
