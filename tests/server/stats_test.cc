// prism_stats against values computed by hand and from closed forms / tables.
#include <gtest/gtest.h>

#include <cmath>

#include "common/stats/stats.h"

namespace prism {
namespace {

TEST(Stats, MeanStdAndMedian) {
  const MeanStd m = ComputeMeanStd({0.2, 0.4, 0.6});
  EXPECT_DOUBLE_EQ(m.mean, 0.4);
  EXPECT_NEAR(m.std, 0.2, 1e-12);  // sqrt((0.04 + 0 + 0.04) / 2)
  EXPECT_EQ(m.n, 3);
  EXPECT_EQ(ComputeMeanStd({0.7}).std, 0.0);
  EXPECT_EQ(ComputeMeanStd({}).n, 0);
  EXPECT_DOUBLE_EQ(Median({3, 1, 2}), 2);
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_DOUBLE_EQ(Median({}), 0);
}

TEST(Stats, StudentTClosedFormsAndTables) {
  // df = 1 (Cauchy): p = 1 - (2 / pi) atan(|t|).
  for (double t : {0.5, 1.0, 3.0})
    EXPECT_NEAR(StudentTwoSidedP(t, 1), 1 - 2 / M_PI * std::atan(t), 1e-10) << t;
  // df = 2: p = 1 - |t| / sqrt(t^2 + 2).
  for (double t : {0.3, 1.5, -4.0})
    EXPECT_NEAR(StudentTwoSidedP(t, 2), 1 - std::fabs(t) / std::sqrt(t * t + 2), 1e-10) << t;
  // Two-sided 5% critical values from the standard t table.
  EXPECT_NEAR(StudentTwoSidedP(12.706, 1), 0.05, 1e-4);
  EXPECT_NEAR(StudentTwoSidedP(2.776, 4), 0.05, 1e-4);
  EXPECT_NEAR(StudentTwoSidedP(2.228, 10), 0.05, 1e-4);
  EXPECT_NEAR(StudentTwoSidedP(0, 7), 1.0, 1e-12);
}

TEST(Stats, PairedTTestByHand) {
  // d = a - b = {0.1, 0.2, 0.3}: mean 0.2, sd 0.1, t = 0.2 / (0.1 / sqrt 3) = 2 sqrt 3, df 2.
  auto r = PairedTTest({0.5, 0.6, 0.7}, {0.4, 0.4, 0.4});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->mean_diff, 0.2, 1e-12);
  EXPECT_NEAR(r->std_diff, 0.1, 1e-12);
  ASSERT_TRUE(r->t.has_value());
  EXPECT_NEAR(*r->t, 2 * std::sqrt(3.0), 1e-9);
  EXPECT_EQ(r->df, 2);
  const double t = 2 * std::sqrt(3.0);
  EXPECT_NEAR(r->p_value, 1 - t / std::sqrt(t * t + 2), 1e-9);  // = 1 - sqrt(12/14) ~ 0.0742
}

TEST(Stats, PairedTTestDegenerateCases) {
  auto same = PairedTTest({0.5, 0.5}, {0.5, 0.5});
  ASSERT_TRUE(same.ok());
  EXPECT_FALSE(same->t.has_value());
  EXPECT_EQ(same->p_value, 1.0);
  auto shift = PairedTTest({0.6, 0.7}, {0.5, 0.6});
  ASSERT_TRUE(shift.ok());
  EXPECT_FALSE(shift->t.has_value());
  EXPECT_EQ(shift->p_value, 0.0);
  EXPECT_FALSE(PairedTTest({0.5}, {0.4}).ok());
  EXPECT_FALSE(PairedTTest({0.5, 0.1}, {0.4}).ok());
}

TEST(Stats, McNemarExactByHand) {
  // b = 1, c = 9: P(X <= 1 | n = 10) = 11 / 1024; two-sided 22 / 1024.
  EXPECT_NEAR(McNemarExact(1, 9).p_value, 22.0 / 1024, 1e-12);
  EXPECT_NEAR(McNemarExact(9, 1).p_value, 22.0 / 1024, 1e-12);
  // b = 0, c = 6: 2 * (1/2)^6.
  EXPECT_NEAR(McNemarExact(0, 6).p_value, 2.0 / 64, 1e-12);
  // b = 2, c = 8: P(X <= 2 | 10) = (1 + 10 + 45) / 1024.
  EXPECT_NEAR(McNemarExact(2, 8).p_value, 2 * 56.0 / 1024, 1e-12);
  EXPECT_EQ(McNemarExact(5, 5).p_value, 1.0);
  EXPECT_EQ(McNemarExact(0, 0).p_value, 1.0);
  EXPECT_EQ(McNemarExact(3, 4).b, 3);
}

TEST(Stats, SpearmanByHand) {
  // Monotone but not linear: rho = 1; reversed: -1.
  EXPECT_NEAR(*SpearmanCorrelation({1, 2, 3, 4}, {1, 4, 9, 100}), 1.0, 1e-12);
  EXPECT_NEAR(*SpearmanCorrelation({1, 2, 3, 4}, {8, 4, 2, 1}), -1.0, 1e-12);
  // Ranks (1 2 3 4) vs (2 1 4 3): d^2 sum = 4, rho = 1 - 6 * 4 / (4 * 15) = 0.6.
  EXPECT_NEAR(*SpearmanCorrelation({1, 2, 3, 4}, {20, 10, 40, 30}), 0.6, 1e-12);
  EXPECT_FALSE(SpearmanCorrelation({1, 1, 1}, {1, 2, 3}).has_value());  // constant side
  EXPECT_FALSE(SpearmanCorrelation({1}, {1}).has_value());
  EXPECT_FALSE(SpearmanCorrelation({1, 2}, {1, 2, 3}).has_value());
}

TEST(Stats, RocAucByHand) {
  EXPECT_NEAR(*RocAuc({0.9, 0.8, 0.2, 0.1}, {true, true, false, false}), 1.0, 1e-12);
  EXPECT_NEAR(*RocAuc({0.1, 0.2, 0.8, 0.9}, {true, true, false, false}), 0.0, 1e-12);
  // Positives 0.8, 0.3; negatives 0.5, 0.3: pairs (0.8>0.5) 1, (0.8>0.3) 1, (0.3<0.5) 0, (0.3=0.3) 0.5 -> 2.5 / 4.
  EXPECT_NEAR(*RocAuc({0.8, 0.3, 0.5, 0.3}, {true, true, false, false}), 0.625, 1e-12);
  EXPECT_FALSE(RocAuc({0.1, 0.2}, {true, true}).has_value());
  EXPECT_FALSE(RocAuc({0.1}, {true, false}).has_value());
}

}  // namespace
}  // namespace prism
