#include "common/stats/stats.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_statistics_double.h>

namespace prism {
namespace {

// GSL aborts on domain errors by default; we check our inputs instead.
void DisableGslAbort() {
  static const bool once = [] {
    gsl_set_error_handler_off();
    return true;
  }();
  (void)once;
}

}  // namespace

MeanStd ComputeMeanStd(const std::vector<double>& values) {
  MeanStd r;
  r.n = static_cast<int>(values.size());
  if (values.empty()) return r;
  double sum = 0;
  for (double v : values) sum += v;
  r.mean = sum / r.n;
  if (r.n < 2) return r;
  double ss = 0;
  for (double v : values) ss += (v - r.mean) * (v - r.mean);
  r.std = std::sqrt(ss / (r.n - 1));
  return r;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid);
  return 0.5 * (lower + upper);
}

double StudentTwoSidedP(double t, double df) {
  DisableGslAbort();
  const double p = 2.0 * gsl_cdf_tdist_Q(std::fabs(t), df);
  return std::clamp(p, 0.0, 1.0);
}

StatusOr<PairedTTestResult> PairedTTest(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size())
    return InvalidArgument("paired t-test: " + std::to_string(a.size()) + " vs " + std::to_string(b.size()) +
                           " values; pairs need equal lengths");
  if (a.size() < 2) return InvalidArgument("paired t-test: needs at least 2 pairs, got " + std::to_string(a.size()));
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  const MeanStd ms = ComputeMeanStd(d);
  PairedTTestResult r;
  r.n = ms.n;
  r.df = ms.n - 1;
  r.mean_diff = ms.mean;
  r.std_diff = ms.std;
  // Rates are averages of 0/1 outcomes, so differences are exact multiples of
  // 1/episodes; a tiny tolerance keeps float noise from inventing variance.
  if (ms.std <= 1e-12 * std::max(1.0, std::fabs(ms.mean))) {
    r.std_diff = 0;
    r.p_value = std::fabs(ms.mean) <= 1e-12 ? 1.0 : 0.0;
    return r;
  }
  r.t = ms.mean / (ms.std / std::sqrt(static_cast<double>(ms.n)));
  r.p_value = StudentTwoSidedP(*r.t, r.df);
  return r;
}

McNemarResult McNemarExact(int b, int c) {
  DisableGslAbort();
  McNemarResult r;
  r.b = std::max(0, b);
  r.c = std::max(0, c);
  const int n = r.b + r.c;
  if (n == 0) return r;
  const double tail = gsl_cdf_binomial_P(static_cast<unsigned>(std::min(r.b, r.c)), 0.5, static_cast<unsigned>(n));
  r.p_value = std::min(1.0, 2.0 * tail);
  return r;
}

std::optional<double> SpearmanCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) return std::nullopt;
  auto constant = [](const std::vector<double>& v) { return std::all_of(v.begin(), v.end(), [&](double x) { return x == v[0]; }); };
  if (constant(a) || constant(b)) return std::nullopt;
  std::vector<double> work(2 * a.size());
  return gsl_stats_spearman(a.data(), 1, b.data(), 1, a.size(), work.data());
}

std::optional<double> RocAuc(const std::vector<double>& score, const std::vector<bool>& positive) {
  if (score.size() != positive.size()) return std::nullopt;
  std::vector<size_t> order(score.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return score[x] < score[y]; });
  // Average ranks (1-based) over tie groups, then U = sum of positive ranks - P(P+1)/2.
  double rank_sum = 0;
  long pos = 0;
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j < order.size() && score[order[j]] == score[order[i]]) ++j;
    const double avg_rank = 0.5 * (static_cast<double>(i + 1) + static_cast<double>(j));
    for (size_t k = i; k < j; ++k)
      if (positive[order[k]]) rank_sum += avg_rank, ++pos;
    i = j;
  }
  const long neg = static_cast<long>(score.size()) - pos;
  if (pos == 0 || neg == 0) return std::nullopt;
  const double u = rank_sum - 0.5 * static_cast<double>(pos) * static_cast<double>(pos + 1);
  return u / (static_cast<double>(pos) * static_cast<double>(neg));
}

}  // namespace prism
