// Statistics for evaluation results: mean and sample standard deviation, the
// median, a paired t-test (two-sided), McNemar's exact test, and the rank
// measures of the world-model probe (Spearman correlation, ROC AUC).
//
// Conventions:
//   * std is the sample standard deviation (divisor n - 1); 0 when n < 2.
//   * PairedTTest compares a[i] with b[i] (the same seed under two methods);
//     the difference is a - b. Two-sided p from Student's t with n - 1 degrees
//     of freedom (GSL's gsl_cdf_tdist_Q).
//   * McNemarExact takes the discordant counts of matched binary outcomes:
//     b = pairs where the first method succeeded and the second failed,
//     c = the reverse. Under H0 b ~ Binomial(b + c, 1/2); the two-sided exact p
//     is min(1, 2 * P(X <= min(b, c))). With no discordant pairs p = 1.
#pragma once

#include <optional>
#include <vector>

#include "common/util/status.h"

namespace prism {

struct MeanStd {
  double mean = 0;
  double std = 0;  // sample standard deviation (n - 1); 0 when n < 2
  int n = 0;
};

MeanStd ComputeMeanStd(const std::vector<double>& values);

// The median (mean of the middle two for an even count); 0 for an empty list.
double Median(std::vector<double> values);

// Two-sided p-value of Student's t statistic with `df` degrees of freedom (df > 0).
double StudentTwoSidedP(double t, double df);

struct PairedTTestResult {
  int n = 0;                    // pairs
  double mean_diff = 0;         // mean of a - b
  double std_diff = 0;          // sample std of a - b
  std::optional<double> t;      // absent when std_diff == 0 (t is undefined)
  int df = 0;                   // n - 1
  // Two-sided p. When every difference is identical (std_diff == 0): 1 if they
  // are all zero, 0 otherwise (a constant non-zero shift).
  double p_value = 1;
};

// Needs equal lengths and at least two pairs.
StatusOr<PairedTTestResult> PairedTTest(const std::vector<double>& a, const std::vector<double>& b);

struct McNemarResult {
  int b = 0;  // first succeeded, second failed
  int c = 0;  // first failed, second succeeded
  double p_value = 1;
};

McNemarResult McNemarExact(int b, int c);

// Spearman's rank correlation of a[i] with b[i] (ties get their average rank; GSL's
// gsl_stats_spearman). Absent for unequal lengths, fewer than two values, or a
// constant side (the correlation is undefined).
std::optional<double> SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b);

// ROC AUC: the probability that a random positive scores higher than a random
// negative, ties counting one half (the Mann-Whitney U statistic / (P * N)).
// Absent without at least one positive and one negative.
std::optional<double> RocAuc(const std::vector<double>& score, const std::vector<bool>& positive);

}  // namespace prism
