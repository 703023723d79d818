// Layer outputs against values computed by hand or by naive loops in double precision.
#include "common/nn/layers.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/util/random.h"

namespace prism {
namespace {

TEST(Layers, LinearIsWxPlusBWithPytorchLayout) {
  Linear l(3, 2);
  l.weight << 1, 2, 3,  //
      -1, 0, 0.5;       // [out = 2, in = 3]
  l.bias << 0.5, -1;
  Eigen::MatrixXf x(3, 2);
  x << 1, 0,  //
      1, 1,   //
      1, 2;
  Eigen::MatrixXf y(2, 2);
  l.Forward(x, y);
  EXPECT_FLOAT_EQ(y(0, 0), 6.5f);   // 1 + 2 + 3 + 0.5
  EXPECT_FLOAT_EQ(y(1, 0), -1.5f);  // -1 + 0.5 - 1
  EXPECT_FLOAT_EQ(y(0, 1), 8.5f);   // 2 + 6 + 0.5
  EXPECT_FLOAT_EQ(y(1, 1), 0.0f);   // 1 - 1
}

TEST(Layers, ActivationsMatchTheirDefinitions) {
  Eigen::MatrixXf x(1, 9);
  x << -20, -3, -1, -0.5, 0, 0.5, 1, 3, 25;
  Eigen::MatrixXf g = x, s = x, sp = x, r = x;
  GeluInPlace(g);
  SiluInPlace(s);
  SoftplusInPlace(sp);
  ReluInPlace(r);
  for (int i = 0; i < 9; ++i) {
    const double v = x(0, i);
    EXPECT_NEAR(g(0, i), 0.5 * v * (1 + std::erf(v / std::sqrt(2.0))), 2e-6) << v;
    EXPECT_NEAR(s(0, i), v / (1 + std::exp(-v)), 2e-6) << v;
    EXPECT_NEAR(sp(0, i), v > 20 ? v : std::log1p(std::exp(v)), 2e-6) << v;
    EXPECT_EQ(r(0, i), v > 0 ? float(v) : 0.0f);
  }
  EXPECT_NEAR(g(0, 6), 0.8413447460685429, 1e-6);  // GELU(1), exact erf form (tanh form gives 0.8411920)
}

TEST(Layers, GeluStaysWithin1e6OfTheExactErfFormOverItsRange) {
  Eigen::MatrixXf x(1, 12001);
  for (int i = 0; i < x.cols(); ++i) x(0, i) = -6.0f + 0.001f * static_cast<float>(i);
  Eigen::MatrixXf g = x;
  GeluInPlace(g);
  double worst = 0;
  for (int i = 0; i < x.cols(); ++i) {
    const double v = x(0, i);
    worst = std::max(worst, std::abs(g(0, i) - 0.5 * v * (1 + std::erf(v / std::sqrt(2.0)))));
  }
  EXPECT_LT(worst, 1e-6);
  const float big[2] = {-30.0f, 30.0f};
  Eigen::MatrixXf e = Eigen::Map<const Eigen::MatrixXf>(big, 1, 2);
  GeluInPlace(e);
  EXPECT_EQ(e(0, 0), 0.0f);
  EXPECT_EQ(e(0, 1), 30.0f);
}

TEST(Layers, LayerNormNormalisesEachColumn) {
  LayerNorm ln(3);
  ln.weight << 1, 2, 1;
  ln.bias << 0, 0, 1;
  Eigen::MatrixXf x(3, 1);
  x << 1, 2, 3;  // mean 2, biased var 2/3
  ln.ForwardInPlace(x);
  const double inv = 1 / std::sqrt(2.0 / 3 + 1e-5);
  EXPECT_NEAR(x(0, 0), -inv, 1e-5);
  EXPECT_NEAR(x(1, 0), 0.0, 1e-6);
  EXPECT_NEAR(x(2, 0), inv + 1, 1e-5);
}

// GELU(LayerNorm(x + bias)) against the definition in double precision, on both of the kernel's paths: the
// register-held columns (192 and 128 rows: 12 and 8 AVX-512 packets) and the step-by-step fallback (384 rows,
// the shipped PushT predictor's width; 100, 40 rows), for a column block of a larger matrix (outer stride > rows)
// and columns whose mean dwarfs their spread.
TEST(Layers, BiasLayerNormGeluMatchesTheDefinitionOnBothPaths) {
  for (const int rows : {384, 192, 128, 100, 40}) {
    LayerNorm ln(rows);
    ln.weight = Eigen::VectorXf::Random(rows) * 2.0f;
    ln.bias = Eigen::VectorXf::Random(rows);
    const LayerNormGelu fused(ln);
    const Eigen::VectorXf bias = Eigen::VectorXf::Random(rows);
    Eigen::MatrixXf big = Eigen::MatrixXf::Random(rows + 7, 9) * 3.0f;
    big.col(4).array() += 50.0f;  // mean 50, spread 3
    big.col(5).setConstant(1.5f);  // zero variance: eps alone
    const Eigen::MatrixXf before = big;
    Eigen::Ref<Eigen::MatrixXf> block = big.topRows(rows);
    BiasLayerNormGeluInPlace(bias, fused, block);
    for (int c = 0; c < big.cols(); ++c) {
      // x + bias is a float sum in the contract (as PyTorch's Linear output); the rest in double.
      const Eigen::VectorXf sum = before.col(c).head(rows) + bias;
      const Eigen::VectorXd v = sum.cast<double>();
      const double mean = v.mean();
      const double var = (v.array() - mean).square().mean();
      // A float mean carries rounding in proportion to |mean|; centred values inherit it over the spread.
      const double tol = 5e-6 * (1 + std::abs(mean) / std::sqrt(var + 1e-5) / 8);
      double worst = 0;
      for (int r = 0; r < rows; ++r) {
        const double y = (v(r) - mean) / std::sqrt(var + 1e-5) * ln.weight(r) + ln.bias(r);
        worst = std::max(worst, std::abs(big(r, c) - 0.5 * y * (1 + std::erf(y / std::sqrt(2.0)))));
      }
      EXPECT_LT(worst, tol) << rows << " rows, column " << c;
      for (int r = rows; r < rows + 7; ++r) EXPECT_EQ(big(r, c), before(r, c)) << "row " << r << " outside the block";
    }
  }
}

TEST(Layers, BatchNormUsesRunningStatistics) {
  BatchNorm bn(2);
  bn.weight << 2, 1;
  bn.bias << 0, 1;
  bn.running_mean << 1, -1;
  bn.running_var << 4, 0.25;
  Eigen::MatrixXf x(2, 2);
  x << 3, 1,  //
      0, -1;
  bn.ForwardInPlace(x);
  EXPECT_NEAR(x(0, 0), (3 - 1) / std::sqrt(4 + 1e-5) * 2, 1e-5);
  EXPECT_NEAR(x(0, 1), 0.0, 1e-6);
  EXPECT_NEAR(x(1, 0), (0 + 1) / std::sqrt(0.25 + 1e-5) + 1, 1e-5);
  EXPECT_NEAR(x(1, 1), 1.0, 1e-6);
}

// Direct convolution from the definition, in double, on CHW-indexed accessors.
double NaiveConv(const Conv2d& c, const Eigen::MatrixXf& x, int h, int w, int o, int oy, int ox) {
  double acc = c.bias[o];
  for (int i = 0; i < c.in_channels; ++i)
    for (int ky = 0; ky < c.kernel; ++ky)
      for (int kx = 0; kx < c.kernel; ++kx) {
        const int iy = oy * c.stride - c.padding + ky, ix = ox * c.stride - c.padding + kx;
        if (iy < 0 || iy >= h || ix < 0 || ix >= w) continue;
        acc += double(c.weight(o, (i * c.kernel + ky) * c.kernel + kx)) * x(i, iy * w + ix);
      }
  return acc;
}

TEST(Layers, Conv2dMatchesTheDefinition) {
  struct Case { int in, out, k, s, p, h, w; };
  for (const Case& t : {Case{3, 4, 3, 1, 1, 5, 6}, Case{2, 3, 4, 2, 1, 8, 8}, Case{1, 2, 2, 2, 0, 5, 5}}) {
    Conv2d c(t.in, t.out, t.k, t.s, t.p);
    std::vector<ParamRef> params;
    c.Params("conv", &params);
    RandomInitParams(params, 17);
    Eigen::MatrixXf x(t.in, t.h * t.w);
    FillUniform(5, x.data(), x.size());
    Eigen::MatrixXf cols, y;
    c.Forward(x, t.h, t.w, &cols, &y);
    const int oh = c.OutSize(t.h), ow = c.OutSize(t.w);
    ASSERT_EQ(y.rows(), t.out);
    ASSERT_EQ(y.cols(), oh * ow);
    for (int o = 0; o < t.out; ++o)
      for (int oy = 0; oy < oh; ++oy)
        for (int ox = 0; ox < ow; ++ox) EXPECT_NEAR(y(o, oy * ow + ox), NaiveConv(c, x, t.h, t.w, o, oy, ox), 1e-5);
  }
}

TEST(Layers, Conv2dHandExample) {
  // 1 channel 3x3 input 1..9, 2x2 kernel of ones, stride 1, no padding: sums of 2x2 windows.
  Conv2d c(1, 1, 2, 1, 0);
  c.weight.setOnes();
  Eigen::MatrixXf x(1, 9);
  x << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  Eigen::MatrixXf cols, y;
  c.Forward(x, 3, 3, &cols, &y);
  ASSERT_EQ(y.cols(), 4);
  EXPECT_FLOAT_EQ(y(0, 0), 12);
  EXPECT_FLOAT_EQ(y(0, 1), 16);
  EXPECT_FLOAT_EQ(y(0, 2), 24);
  EXPECT_FLOAT_EQ(y(0, 3), 28);
}

TEST(Layers, RandomInitIsSeededAndBoundedByFanIn) {
  Linear a(100, 10), b(100, 10);
  std::vector<ParamRef> pa, pb;
  a.Params("l", &pa);
  b.Params("l", &pb);
  RandomInitParams(pa, 1);
  RandomInitParams(pb, 1);
  EXPECT_EQ(a.weight, b.weight);
  EXPECT_LE(a.weight.cwiseAbs().maxCoeff(), 0.1f);
  EXPECT_GT(a.weight.cwiseAbs().maxCoeff(), 0.09f);
  EXPECT_LE(a.bias.cwiseAbs().maxCoeff(), 0.1f);
  RandomInitParams(pb, 2);
  EXPECT_NE(a.weight, b.weight);
}

}  // namespace
}  // namespace prism
