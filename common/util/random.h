// Counter-based random numbers: every draw is a pure function of (key, counter).
//
// A plan call's randomness must depend only on (sweep seed, episode, plan call,
// iteration), never on thread timing or on how many draws happened before. So
// there is no generator state to share: callers derive a key with DeriveKey()
// and fill buffers with FillStandardNormal(key, ...), which hashes the index of
// each output with SplitMix64's finaliser (a bijective 64-bit mixer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include <Eigen/Core>

namespace prism {

// SplitMix64 finaliser: a bijection of 64-bit words with good avalanche.
constexpr uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Folds a list of integers (seed, episode, call index, ...) into one key.
// Order matters: DeriveKey({1, 2}) != DeriveKey({2, 1}).
uint64_t DeriveKey(std::initializer_list<uint64_t> parts);

// The i-th 64 random bits of stream `key`.
inline uint64_t CounterBits(uint64_t key, uint64_t i) { return Mix64(key ^ Mix64(i)); }

// Fills out[0..n) with uniform floats in [0, 1), element i from CounterBits(key, i).
void FillUniform(uint64_t key, float* out, size_t n);

// Aligned buffers for FillStandardNormal, reused across calls (no allocation once sized).
struct NormalScratch {
  Eigen::ArrayXf radius, angle, cosine, sine;
};

// Fills out[0..n) with standard normal floats (Box-Muller on counter-based
// uniforms, vectorised with Eigen). The transcendental math runs on aligned,
// packet-padded scratch, so every element takes the same (vector) code path and
// the result never depends on the alignment of `out`.
// Element j depends only on (key, j): a longer draw extends a shorter one.
void FillStandardNormal(uint64_t key, float* out, size_t n, NormalScratch* scratch);

}  // namespace prism
