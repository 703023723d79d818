// small_gemm.h: libxsmm's kernels against Eigen's product, strides and accumulation, the bf16 path
// against fp32, and the fallbacks (odd k, the Eigen backend, CPUs without AVX512-BF16).
#include "common/nn/small_gemm.h"

#include <gtest/gtest.h>

namespace prism {
namespace {

float RelErr(const Eigen::MatrixXf& a, const Eigen::MatrixXf& b) { return (a - b).norm() / b.norm(); }

struct BackendGuard {
  ~BackendGuard() { SetGemmBackend(GemmBackend::kXsmm); }
};

class GemmShapes : public ::testing::TestWithParam<std::tuple<int, int, int>> {};

TEST_P(GemmShapes, XsmmMatchesEigenOnStridedBlocksWithAndWithoutAccumulation) {
  const auto [m, k, n] = GetParam();
  const RowMatrixXf w = RowMatrixXf::Random(m, k);
  const GemmWeight g(w);
  ASSERT_EQ(g.rows(), m);
  ASSERT_EQ(g.cols(), k);
  // B is a block of a taller matrix (ldb > k), C a block of another (ldc > m).
  const Eigen::MatrixXf big_b = Eigen::MatrixXf::Random(k + 7, n);
  const Eigen::MatrixXf c0 = Eigen::MatrixXf::Random(m + 3, n);
  const Eigen::MatrixXf expect_set = w * big_b.middleRows(5, k);
  const Eigen::MatrixXf expect_acc = c0.middleRows(1, m) + expect_set;

  Eigen::MatrixXf c = c0;
  g.Multiply(big_b.data() + 5, big_b.rows(), n, c.data() + 1, c.rows(), /*accumulate=*/false);
  EXPECT_LT(RelErr(c.middleRows(1, m), expect_set), 1e-6f);
  EXPECT_EQ(c.row(0), c0.row(0)) << "rows outside the block must not be written";
  EXPECT_EQ(c.bottomRows(2), c0.bottomRows(2));

  c = c0;
  g.Multiply(big_b.data() + 5, big_b.rows(), n, c.data() + 1, c.rows(), /*accumulate=*/true);
  EXPECT_LT(RelErr(c.middleRows(1, m), expect_acc), 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(RolloutShapes, GemmShapes,
                         ::testing::Values(std::tuple{192, 192, 128}, std::tuple{64, 192, 32}, std::tuple{192, 32, 640},
                                           std::tuple{64, 10, 50}, std::tuple{7, 25, 3}, std::tuple{1, 1, 1}));

TEST(Gemm, EigenBackendIsEigensOwnProduct) {
  BackendGuard guard;
  const RowMatrixXf w = RowMatrixXf::Random(48, 40);
  const Eigen::MatrixXf b = Eigen::MatrixXf::Random(40, 9);
  const GemmWeight g(w);
  SetGemmBackend(GemmBackend::kEigen);
  EXPECT_EQ(CurrentGemmBackend(), GemmBackend::kEigen);
  Eigen::MatrixXf c(48, 9);
  g.Multiply(b, c, false);
  const Eigen::MatrixXf expect = w * b;
  EXPECT_EQ(c, expect);
  EXPECT_EQ(g.EffectivePrecision(Precision::kBf16), Precision::kFp32) << "bf16 runs only on libxsmm's kernels";
}

TEST(Gemm, Bf16IsCloseToFp32WhereTheCpuHasIt) {
  const RowMatrixXf w = RowMatrixXf::Random(192, 192);
  const Eigen::MatrixXf b = Eigen::MatrixXf::Random(192, 128);
  const GemmWeight g(w);
  if (!CpuHasBf16()) {
    EXPECT_FALSE(g.has_bf16());
    EXPECT_EQ(g.EffectivePrecision(Precision::kBf16), Precision::kFp32);
    GTEST_SKIP() << "no AVX512-BF16 on this CPU: bf16 falls back to fp32 (checked above)";
  }
  ASSERT_TRUE(g.has_bf16());
  EXPECT_EQ(g.EffectivePrecision(Precision::kBf16), Precision::kBf16);
  GemmScratch scratch;
  Eigen::MatrixXf c16(192, 128), c32(192, 128);
  g.Multiply(b, c16, false, Precision::kBf16, &scratch);
  g.Multiply(b, c32, false, Precision::kFp32);
  const float err = RelErr(c16, c32);
  EXPECT_LT(err, 1e-2f);
  EXPECT_GT(err, 1e-5f) << "bf16 inputs must actually be rounded";
}

TEST(Gemm, OddInnerDimensionsFallBackToFp32) {
  const RowMatrixXf w = RowMatrixXf::Random(16, 25);
  const GemmWeight g(w);
  EXPECT_FALSE(g.has_bf16());
  EXPECT_EQ(g.EffectivePrecision(Precision::kBf16), Precision::kFp32);
  const Eigen::MatrixXf b = Eigen::MatrixXf::Random(25, 4);
  Eigen::MatrixXf c(16, 4);
  GemmScratch scratch;
  g.Multiply(b, c, false, Precision::kBf16, &scratch);
  EXPECT_LT(RelErr(c, w * b), 1e-6f) << "asked for bf16 with odd k: the multiply must run in fp32";
}

TEST(Gemm, NamesParse) {
  GemmBackend b;
  EXPECT_TRUE(ParseGemmBackend("eigen", &b));
  EXPECT_EQ(b, GemmBackend::kEigen);
  EXPECT_TRUE(ParseGemmBackend("xsmm", &b));
  EXPECT_EQ(b, GemmBackend::kXsmm);
  EXPECT_FALSE(ParseGemmBackend("blas", &b));
  Precision p;
  EXPECT_TRUE(ParsePrecision("bf16", &p));
  EXPECT_EQ(p, Precision::kBf16);
  EXPECT_STREQ(PrecisionName(p), "bf16");
  EXPECT_FALSE(ParsePrecision("fp16", &p));
}

}  // namespace
}  // namespace prism
