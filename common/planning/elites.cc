#include "common/planning/elites.h"

#include <algorithm>
#include <numeric>

namespace prism {

void SelectLowest(const Eigen::Ref<const Eigen::VectorXf>& costs, int k, std::vector<int>* order) {
  const int n = static_cast<int>(costs.size());
  if (k <= 0 || k > n) k = n;
  order->resize(n);
  std::iota(order->begin(), order->end(), 0);
  // NaN costs sort last so a diverged rollout never becomes an elite.
  auto less = [&costs](int a, int b) {
    const float ca = costs[a], cb = costs[b];
    const bool na = std::isnan(ca), nb = std::isnan(cb);
    if (na != nb) return nb;
    if (!na && ca != cb) return ca < cb;
    return a < b;
  };
  std::partial_sort(order->begin(), order->begin() + k, order->end(), less);
  order->resize(k);
}

}  // namespace prism
