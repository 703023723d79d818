// Small dense GEMMs for the plan loop: C = W B (or C += W B), W a constant weight matrix prepared once.
//
//   shapes     W: m x k (PyTorch's [out, in]); B: k x n column-major, leading dimension ldb >= k;
//              C: m x n column-major, leading dimension ldc >= m. In the rollout n is K candidates
//              (or K*H action blocks) and m, k are layer widths (32..256): shapes where a general
//              BLAS spends much of its time packing.
//   backends   libxsmm (Debian's libxsmm-dev): a kernel generated at run time for the exact (m, n, k),
//              no packing; the default. Eigen: the reference and the fallback where libxsmm has no
//              kernel. On this project's shapes libxsmm runs 1.4-2.3x Eigen (docs/performance.md,
//              bench/gemm_benchmark); OpenBLAS and BLIS were slower than Eigen there.
//   precision  kFp32: float inputs and accumulation. kBf16: W and B rounded to bfloat16 (round to
//              nearest even; relative error <= 2^-9 per input), products accumulated in float by
//              AVX512-BF16 (vdpbf16ps), C in float. Only where the CPU has AVX512-BF16 and k is
//              even; otherwise the multiply runs in fp32 (`EffectivePrecision` says which).
//
// The backends sum in different orders, so their results differ in the last bits (about 1e-6
// relative): episodes stay deterministic for one backend and CPU, not bit-identical across them.
// Thread-safety: a GemmWeight is read-only after construction and may be shared by threads; a
// GemmScratch (bf16's converted B) belongs to one thread.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/nn/layers.h"
#include "common/util/precision.h"

namespace prism {

enum class GemmBackend { kXsmm, kEigen };
const char* GemmBackendName(GemmBackend b);      // "xsmm" | "eigen"
bool ParseGemmBackend(const std::string& name, GemmBackend* out);
// Process-wide backend (default kXsmm): for benchmarks that compare the two. Set it before planning
// starts; it is read, not locked, on every multiply.
void SetGemmBackend(GemmBackend b);
GemmBackend CurrentGemmBackend();

// True where the CPU runs AVX512-BF16 (checked once, at run time).
bool CpuHasBf16();

struct GemmScratch {
  std::vector<uint16_t> b_bf16;  // B rounded to bfloat16, k x n contiguous
};

class GemmWeight {
 public:
  GemmWeight() = default;
  // Copies W (row-major [m, k]) into the layouts the backends read: column-major fp32, and, where
  // CpuHasBf16() and k is even, bfloat16 in libxsmm's VNNI-2 layout (pairs of k interleaved).
  explicit GemmWeight(const RowMatrixXf& w);

  int rows() const { return m_; }
  int cols() const { return k_; }
  bool has_bf16() const { return !vnni_.empty(); }
  // The precision Multiply runs at when `requested` is asked for.
  Precision EffectivePrecision(Precision requested) const;

  // C = W B (accumulate: C += W B). b, c as in the file comment; n >= 1. Allocates nothing once
  // `scratch` has grown (bf16 only; may be null for fp32).
  void Multiply(const float* b, int64_t ldb, int64_t n, float* c, int64_t ldc, bool accumulate,
                Precision precision = Precision::kFp32, GemmScratch* scratch = nullptr) const;

  // Eigen-friendly forms: C = W B over a block of a column-major matrix.
  template <typename B, typename C>
  void Multiply(const B& b, C&& c, bool accumulate, Precision precision = Precision::kFp32,
                GemmScratch* scratch = nullptr) const {
    Multiply(b.data(), b.outerStride(), b.cols(), c.data(), c.outerStride(), accumulate, precision, scratch);
  }

 private:
  int m_ = 0, k_ = 0;
  RowMatrixXf row_;             // Eigen's operand (and the reference)
  Eigen::MatrixXf col_;         // libxsmm's fp32 operand
  std::vector<uint16_t> vnni_;  // libxsmm's bf16 operand: element (i, j) at (j / 2) * 2m + 2i + j % 2
};

}  // namespace prism
