// Selecting the k lowest-cost candidates, deterministically (ties by index).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace prism {

// Fills `order` with the indices of the `k` lowest costs in ascending (cost, index)
// order; k <= 0 or k > K means all K. `order` keeps its capacity between calls.
void SelectLowest(const Eigen::Ref<const Eigen::VectorXf>& costs, int k, std::vector<int>* order);

}  // namespace prism
