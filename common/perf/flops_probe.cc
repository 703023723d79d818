#include "common/perf/flops_probe.h"

#include <algorithm>
#include <chrono>

namespace prism {
namespace {

// 16 floats: one AVX-512 register, or two AVX2 registers where that is the widest.
typedef float V16 __attribute__((vector_size(64)));
constexpr int kChains = 16;  // enough independent chains to cover FMA latency x ports

double RunOnce(long iters) {
  V16 acc[kChains];
  const V16 m = {0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f,
                 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f, 0.999999f};
  const V16 c = m * 1e-6f;
  for (int i = 0; i < kChains; ++i) acc[i] = m * static_cast<float>(i + 1);
  const auto t0 = std::chrono::steady_clock::now();
  for (long it = 0; it < iters; ++it) {
    for (int i = 0; i < kChains; ++i) acc[i] = acc[i] * m + c;  // contracts to one FMA with -march
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  float sink = 0;
  for (int i = 0; i < kChains; ++i)
    for (int l = 0; l < 16; ++l) sink += acc[i][l];  // every lane is used, so none is dropped
  asm volatile("" ::"x"(sink));
  return 2.0 * 16 * kChains * static_cast<double>(iters) / s / 1e9;
}

}  // namespace

double MeasurePeakGflops(double seconds) {
  // Calibrate the iteration count to the requested duration.
  long iters = 1 << 16;
  for (;;) {
    const auto t0 = std::chrono::steady_clock::now();
    RunOnce(iters);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s > seconds / 4 || iters > (1L << 40)) {
      iters = static_cast<long>(iters * (seconds / std::max(s, 1e-6)));
      break;
    }
    iters *= 4;
  }
  double best = 0;
  for (int r = 0; r < 3; ++r) best = std::max(best, RunOnce(std::max(iters, 1L)));
  return best;
}

}  // namespace prism
