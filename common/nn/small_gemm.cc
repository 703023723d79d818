#include "common/nn/small_gemm.h"

#include <immintrin.h>
#include <libxsmm.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>

// libxsmm.a's own BLAS fallback (libxsmm_?gemm for shapes it will not generate) refers to the Fortran
// BLAS. prism calls only the generated kernels, never that fallback, so these definitions satisfy the
// link and abort loudly if it is ever reached. They are hidden: a binary that also links libtorch keeps
// libtorch's real BLAS, which an exported definition here would shadow.
#define PRISM_NO_BLAS(name)                                                                         \
  extern "C" __attribute__((visibility("hidden"))) void name() {                                   \
    std::fprintf(stderr, "prism: libxsmm called BLAS " #name ", which prism does not link\n");     \
    std::abort();                                                                                   \
  }
PRISM_NO_BLAS(sgemm_)
PRISM_NO_BLAS(dgemm_)
PRISM_NO_BLAS(sgemv_)
PRISM_NO_BLAS(dgemv_)
#undef PRISM_NO_BLAS

namespace prism {
namespace {

std::atomic<GemmBackend> g_backend{GemmBackend::kXsmm};

bool InitXsmm() {
  libxsmm_init();
  return true;
}

// float -> bfloat16, round to nearest even (as libxsmm_rne_convert_fp32_bf16, whose loop is scalar):
// 32 values per AVX512-BF16 instruction. Called only where CpuHasBf16().
__attribute__((target("avx512f,avx512bw,avx512bf16"))) void ToBf16(const float* in, uint16_t* out, int64_t n) {
  int64_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m512bh v = _mm512_cvtne2ps_pbh(_mm512_loadu_ps(in + i + 16), _mm512_loadu_ps(in + i));
    _mm512_storeu_si512(out + i, reinterpret_cast<__m512i>(v));
  }
  if (i < n)
    libxsmm_rne_convert_fp32_bf16(in + i, reinterpret_cast<libxsmm_bfloat16*>(out + i), static_cast<unsigned int>(n - i));
}

}  // namespace

const char* GemmBackendName(GemmBackend b) { return b == GemmBackend::kEigen ? "eigen" : "xsmm"; }

bool ParseGemmBackend(const std::string& name, GemmBackend* out) {
  if (name == "xsmm") *out = GemmBackend::kXsmm;
  else if (name == "eigen") *out = GemmBackend::kEigen;
  else return false;
  return true;
}

void SetGemmBackend(GemmBackend b) { g_backend.store(b, std::memory_order_relaxed); }
GemmBackend CurrentGemmBackend() { return g_backend.load(std::memory_order_relaxed); }

bool CpuHasBf16() {
  static const bool has = [] {
    InitXsmm();
    return __builtin_cpu_supports("avx512bf16") && libxsmm_get_target_archid() >= LIBXSMM_X86_AVX512_CPX;
  }();
  return has;
}

GemmWeight::GemmWeight(const RowMatrixXf& w)
    : m_(static_cast<int>(w.rows())), k_(static_cast<int>(w.cols())), row_(w), col_(w) {
  static const bool init = InitXsmm();
  (void)init;
  if (CpuHasBf16() && k_ % 2 == 0) {
    std::vector<libxsmm_bfloat16> plain(static_cast<size_t>(m_) * k_);
    libxsmm_rne_convert_fp32_bf16(col_.data(), plain.data(), static_cast<unsigned int>(plain.size()));
    vnni_.resize(plain.size());
    for (int j = 0; j < k_; ++j)
      for (int i = 0; i < m_; ++i)
        vnni_[static_cast<size_t>(j / 2) * 2 * m_ + 2 * i + j % 2] = plain[static_cast<size_t>(j) * m_ + i];
  }
}

Precision GemmWeight::EffectivePrecision(Precision requested) const {
  return requested == Precision::kBf16 && has_bf16() && CurrentGemmBackend() == GemmBackend::kXsmm ? Precision::kBf16
                                                                                                  : Precision::kFp32;
}

void GemmWeight::Multiply(const float* b, int64_t ldb, int64_t n, float* c, int64_t ldc, bool accumulate,
                          Precision precision, GemmScratch* scratch) const {
  const libxsmm_blasint m = m_, k = k_, nn = static_cast<libxsmm_blasint>(n);
  const float alpha = 1.0f, beta = accumulate ? 1.0f : 0.0f;
  if (CurrentGemmBackend() == GemmBackend::kXsmm) {
    if (precision == Precision::kBf16 && has_bf16() && scratch != nullptr) {
      scratch->b_bf16.resize(static_cast<size_t>(k) * nn);
      uint16_t* b16 = scratch->b_bf16.data();
      if (ldb == k) {
        ToBf16(b, b16, static_cast<int64_t>(k) * nn);
      } else {
        for (libxsmm_blasint j = 0; j < nn; ++j) ToBf16(b + j * ldb, b16 + j * k, k);
      }
      auto* bb = reinterpret_cast<libxsmm_bfloat16*>(b16);
      const libxsmm_blasint lda = m, ldb16 = k, ldc_ = static_cast<libxsmm_blasint>(ldc);
      const int flags = LIBXSMM_GEMM_FLAG_VNNI_A;
      if (libxsmm_bsmmfunction kernel = libxsmm_bsmmdispatch(m, nn, k, &lda, &ldb16, &ldc_, &alpha, &beta, &flags, nullptr)) {
        kernel(reinterpret_cast<const libxsmm_bfloat16*>(vnni_.data()), bb, c);
        return;
      }
    }
    const libxsmm_blasint lda = m, ldb_ = static_cast<libxsmm_blasint>(ldb), ldc_ = static_cast<libxsmm_blasint>(ldc);
    if (libxsmm_smmfunction kernel = libxsmm_smmdispatch(m, nn, k, &lda, &ldb_, &ldc_, &alpha, &beta, nullptr, nullptr)) {
      kernel(col_.data(), b, c);
      return;
    }
  }
  Eigen::Map<const Eigen::MatrixXf, 0, Eigen::OuterStride<>> bm(b, k, nn, Eigen::OuterStride<>(ldb));
  Eigen::Map<Eigen::MatrixXf, 0, Eigen::OuterStride<>> cm(c, m, nn, Eigen::OuterStride<>(ldc));
  if (accumulate) cm.noalias() += row_ * bm;
  else cm.noalias() = row_ * bm;
}

}  // namespace prism
