// The rollout's GEMM shapes through common/nn/small_gemm.h, per library and precision: the
// comparison behind the choice of libxsmm (docs/performance.md). One thread.
//   m x k weight times a k x n batch; n = K candidates (or K*H action blocks), k and m layer widths:
//   192x192 (history and hidden layers of the default predictor), 64x192 (output), 192x32 (action
//   half of the first layer, over K*H = 5K columns), 256x256 (a wider predictor).
//   build/bench/gemm_benchmark --benchmark_filter='Gemm/.*/192/192/128'
// Beside them, the element-wise step after each hidden GEMM: bias + LayerNorm + GELU over a hidden x K
// block, the fused kernel (BiasLayerNormGeluInPlace) against the separate steps it replaced.
//   build/bench/gemm_benchmark --benchmark_filter='BiasLayerNormGelu'
#include <benchmark/benchmark.h>

#include "common/nn/layers.h"
#include "common/nn/small_gemm.h"

namespace prism {
namespace {

void BM_Gemm(benchmark::State& state, GemmBackend backend, Precision precision) {
  const int m = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1));
  const int n = static_cast<int>(state.range(2));
  SetGemmBackend(backend);
  const GemmWeight w(RowMatrixXf::Random(m, k));
  if (w.EffectivePrecision(precision) != precision) {
    state.SkipWithError("bf16 needs AVX512-BF16 and the xsmm backend");
    return;
  }
  const Eigen::MatrixXf b = Eigen::MatrixXf::Random(k, n);
  Eigen::MatrixXf c(m, n);
  GemmScratch scratch;
  for (auto _ : state) {
    w.Multiply(b, c, /*accumulate=*/false, precision, &scratch);
    benchmark::DoNotOptimize(c.data());
  }
  SetGemmBackend(GemmBackend::kXsmm);
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * m * k * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void Shapes(benchmark::internal::Benchmark* b) {
  for (int n : {32, 128}) {
    b->Args({192, 192, n});
    b->Args({64, 192, n});
    b->Args({192, 32, 5 * n});
    b->Args({256, 256, n});
  }
}

BENCHMARK_CAPTURE(BM_Gemm, eigen_fp32, GemmBackend::kEigen, Precision::kFp32)->Apply(Shapes);
BENCHMARK_CAPTURE(BM_Gemm, xsmm_fp32, GemmBackend::kXsmm, Precision::kFp32)->Apply(Shapes);
BENCHMARK_CAPTURE(BM_Gemm, xsmm_bf16, GemmBackend::kXsmm, Precision::kBf16)->Apply(Shapes);

// rows x K activations; each iteration restores the input first (a copy, in both variants).
void BM_BiasLayerNormGelu(benchmark::State& state, bool fused) {
  const int rows = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1));
  LayerNorm norm(rows);
  norm.weight = Eigen::VectorXf::Random(rows);
  norm.bias = Eigen::VectorXf::Random(rows);
  const LayerNormGelu prepared(norm);
  const Eigen::VectorXf bias = Eigen::VectorXf::Random(rows);
  const Eigen::MatrixXf input = Eigen::MatrixXf::Random(rows, k) * 3.0f;
  Eigen::MatrixXf x(rows, k);
  for (auto _ : state) {
    x = input;
    if (fused) {
      BiasLayerNormGeluInPlace(bias, prepared, x);
    } else {
      x.colwise() += bias;
      norm.ForwardInPlace(x);
      GeluInPlace(x);
    }
    benchmark::DoNotOptimize(x.data());
  }
}
// At 384 rows (24 AVX-512 packets) `fused` runs BiasLayerNormGeluInPlace's step-by-step path (no 24-packet case).
BENCHMARK_CAPTURE(BM_BiasLayerNormGelu, fused, true)->Args({192, 128})->Args({256, 128})->Args({384, 128});
BENCHMARK_CAPTURE(BM_BiasLayerNormGelu, separate_steps, false)->Args({192, 128})->Args({256, 128})->Args({384, 128});

}  // namespace
}  // namespace prism

BENCHMARK_MAIN();
