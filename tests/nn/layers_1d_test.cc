// The 1-D layers of common/nn/layers_1d.h against hand-computed values and their definitions.
#include "common/nn/layers_1d.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/util/random.h"

namespace prism {
namespace {

Eigen::MatrixXf Random(int rows, int cols, uint64_t key) {
  Eigen::MatrixXf m(rows, cols);
  FillUniform(key, m.data(), static_cast<size_t>(m.size()));
  return (m.array() * 2.0f - 1.0f).matrix();
}

TEST(Layers1d, Conv1dHandExamples) {
  // x = 1 2 3 4, kernel (1, 0, -1), padding 1: y[t] = x[t-1] - x[t+1] (zero outside), + bias 0.5.
  Conv1d c(1, 1, 3, 1, 1);
  c.weight << 1, 0, -1;
  c.bias << 0.5f;
  Eigen::MatrixXf x(1, 4), cols, y;
  x << 1, 2, 3, 4;
  c.Forward(x, &cols, &y);
  ASSERT_EQ(y.cols(), 4);
  EXPECT_FLOAT_EQ(y(0, 0), -1.5f);
  EXPECT_FLOAT_EQ(y(0, 1), -1.5f);
  EXPECT_FLOAT_EQ(y(0, 2), -1.5f);
  EXPECT_FLOAT_EQ(y(0, 3), 3.5f);
  // Stride 2 (the UNet's downsampling): steps 0 and 2 only.
  Conv1d down(1, 1, 3, 2, 1);
  down.weight << 1, 0, -1;
  down.Forward(x, &cols, &y);
  ASSERT_EQ(y.cols(), 2);
  EXPECT_FLOAT_EQ(y(0, 0), -2.0f);
  EXPECT_FLOAT_EQ(y(0, 1), -2.0f);
}

TEST(Layers1d, Conv1dMatchesTheDefinition) {
  for (int stride : {1, 2}) {
    Conv1d c(3, 5, 5, stride, 2);
    std::vector<ParamRef> params;
    c.Params("conv", &params);
    ASSERT_EQ(params[0].shape, (std::vector<int64_t>{5, 3, 5}));
    RandomInitParams(params, 7);
    const Eigen::MatrixXf x = Random(3, 9, 11);
    Eigen::MatrixXf cols, y;
    c.Forward(x, &cols, &y);
    ASSERT_EQ(y.cols(), c.OutLength(9));
    for (int o = 0; o < 5; ++o)
      for (int t = 0; t < y.cols(); ++t) {
        double want = c.bias[o];
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 5; ++k) {
            const int s = t * stride - 2 + k;
            if (s >= 0 && s < 9) want += c.weight(o, i * 5 + k) * x(i, s);
          }
        EXPECT_NEAR(y(o, t), want, 1e-5) << o << " " << t;
      }
  }
}

TEST(Layers1d, ConvTranspose1dHandExample) {
  // The UNet's upsampling (k 4, stride 2, padding 1) doubles the length: x = (1, 2), w = (1, 2, 3, 4).
  // x0 lands at -1..2 (w0 falls off), x1 at 1..4 (w3 falls off): y = (2, 3 + 2, 4 + 4, 6).
  ConvTranspose1d u(1, 1, 4, 2, 1);
  u.weight << 1, 2, 3, 4;
  Eigen::MatrixXf x(1, 2), cols, y;
  x << 1, 2;
  u.Forward(x, &cols, &y);
  ASSERT_EQ(y.cols(), 4);
  EXPECT_FLOAT_EQ(y(0, 0), 2);
  EXPECT_FLOAT_EQ(y(0, 1), 5);
  EXPECT_FLOAT_EQ(y(0, 2), 8);
  EXPECT_FLOAT_EQ(y(0, 3), 6);
}

TEST(Layers1d, ConvTranspose1dMatchesTheDefinition) {
  ConvTranspose1d u(4, 3, 4, 2, 1);
  std::vector<ParamRef> params;
  u.Params("up", &params);
  ASSERT_EQ(params[0].shape, (std::vector<int64_t>{4, 3, 4}));
  RandomInitParams(params, 3);
  const Eigen::MatrixXf x = Random(4, 5, 5);
  Eigen::MatrixXf cols, y;
  u.Forward(x, &cols, &y);
  ASSERT_EQ(y.cols(), 10);
  Eigen::MatrixXd want = Eigen::MatrixXd::Zero(3, 10);
  for (int i = 0; i < 4; ++i)
    for (int o = 0; o < 3; ++o)
      for (int t = 0; t < 5; ++t)
        for (int k = 0; k < 4; ++k) {
          const int s = t * 2 - 1 + k;
          if (s >= 0 && s < 10) want(o, s) += u.weight(i, o * 4 + k) * x(i, t);
        }
  for (int o = 0; o < 3; ++o)
    for (int s = 0; s < 10; ++s) EXPECT_NEAR(y(o, s), want(o, s) + u.bias[o], 1e-5);
}

TEST(Layers1d, GroupNormNormalisesEachGroupOverTime) {
  // 4 channels in 2 groups, T = 2. Group 0 holds 1 2 3 4: mean 2.5, biased variance 1.25.
  GroupNorm g(2, 4);
  g.weight << 2, 1, 1, 1;
  g.bias << 0, 0, 0, 10;
  Eigen::MatrixXf x(4, 2);
  x << 1, 2,
       3, 4,
       5, 5,
       5, 7;
  g.ForwardInPlace(x);
  const float s = 1.0f / std::sqrt(1.25f + 1e-5f);
  EXPECT_NEAR(x(0, 0), 2 * (1 - 2.5f) * s, 1e-5);  // weight 2 on channel 0
  EXPECT_NEAR(x(1, 1), (4 - 2.5f) * s, 1e-5);
  // Group 1 holds 5 5 5 7: mean 5.5, variance 0.75.
  const float s1 = 1.0f / std::sqrt(0.75f + 1e-5f);
  EXPECT_NEAR(x(2, 0), (5 - 5.5f) * s1, 1e-5);
  EXPECT_NEAR(x(3, 1), (7 - 5.5f) * s1 + 10, 1e-5);  // bias 10 on channel 3
}

TEST(Layers1d, MishFilmAndTheStepEmbeddingMatchTheirDefinitions) {
  Eigen::MatrixXf m(1, 4);
  m << 0, 1, -1, 30;
  MishInPlace(m);
  EXPECT_FLOAT_EQ(m(0, 0), 0.0f);
  EXPECT_NEAR(m(0, 1), 0.8650984f, 1e-6);   // tanh(log(1 + e))
  EXPECT_NEAR(m(0, 2), -0.3034014f, 1e-6);  // -tanh(log(1 + 1/e))
  EXPECT_FLOAT_EQ(m(0, 3), 30.0f);          // softplus is linear above 20, tanh(30) = 1 in float

  Eigen::MatrixXf x(2, 3);
  x << 1, 2, 3,
       4, 5, 6;
  FilmInPlace(Eigen::Vector2f(2, -1), Eigen::Vector2f(0.5f, 1), x);
  EXPECT_FLOAT_EQ(x(0, 2), 6.5f);
  EXPECT_FLOAT_EQ(x(1, 0), -3.0f);

  // dim 4: half 2, frequencies exp(0) = 1 and exp(-log(10000)) = 1e-4.
  Eigen::VectorXf e;
  SinusoidalEmbedding(2.0f, 4, &e);
  ASSERT_EQ(e.size(), 4);
  EXPECT_NEAR(e[0], std::sin(2.0f), 1e-6);
  EXPECT_NEAR(e[1], std::sin(2e-4f), 1e-7);
  EXPECT_NEAR(e[2], std::cos(2.0f), 1e-6);
  EXPECT_NEAR(e[3], std::cos(2e-4f), 1e-6);
}

}  // namespace
}  // namespace prism
