#include "common/util/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace prism {
namespace {

std::vector<float> Normals(uint64_t key, size_t n) {
  std::vector<float> out(n);
  NormalScratch scratch;
  FillStandardNormal(key, out.data(), n, &scratch);
  return out;
}

TEST(Random, DeriveKeyDependsOnEveryPartAndOrder) {
  EXPECT_EQ(DeriveKey({1, 2, 3}), DeriveKey({1, 2, 3}));
  EXPECT_NE(DeriveKey({1, 2, 3}), DeriveKey({1, 2, 4}));
  EXPECT_NE(DeriveKey({1, 2}), DeriveKey({2, 1}));
  EXPECT_NE(DeriveKey({0}), DeriveKey({0, 0}));
}

TEST(Random, NormalsAreAPureFunctionOfKeyAndIndex) {
  const auto a = Normals(42, 1001), b = Normals(42, 1001), c = Normals(43, 1001);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Element j depends only on (key, j): a shorter draw is a prefix of a longer one,
  // whatever the alignment of the output buffer.
  const auto d = Normals(42, 5000);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), d.begin()));
  std::vector<float> offset(1002);
  NormalScratch scratch;
  FillStandardNormal(42, offset.data() + 1, 1001, &scratch);  // a misaligned destination
  EXPECT_TRUE(std::equal(a.begin(), a.end(), offset.begin() + 1));
}

TEST(Random, NormalMomentsMatchStandardNormal) {
  const size_t n = 200001;  // odd on purpose
  const auto x = Normals(7, n);
  double sum = 0, sq = 0, quart = 0;
  size_t within1 = 0;
  for (float v : x) {
    ASSERT_TRUE(std::isfinite(v));
    sum += v;
    sq += double(v) * v;
    quart += double(v) * v * v * v;
    within1 += std::abs(v) < 1.0f;
  }
  const double mean = sum / n, var = sq / n - mean * mean;
  // Standard errors: mean 1/sqrt(n) = 0.0022, var sqrt(2/n) = 0.0032; allow ~4.5 sigma.
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(var, 1.0, 0.015);
  EXPECT_NEAR(quart / n, 3.0, 0.08);                    // kurtosis of a normal
  EXPECT_NEAR(double(within1) / n, 0.682689, 0.005);    // P(|X| < 1)
}

TEST(Random, UniformInUnitInterval) {
  std::vector<float> u(10000);
  FillUniform(3, u.data(), u.size());
  double sum = 0;
  for (float v : u) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LT(v, 1.0f);
    sum += v;
  }
  EXPECT_NEAR(sum / u.size(), 0.5, 0.015);
}

}  // namespace
}  // namespace prism
