#include "common/planning/gaussian_sampler.h"

#include "common/util/random.h"

namespace prism {

void GaussianSampler::Reserve(int dim, int samples) {
  const Eigen::Index n = static_cast<Eigen::Index>(dim) * std::max(samples - 1, 0);
  if (noise_.size() < n) noise_.resize(n);
}

void GaussianSampler::Sample(const DiagonalGaussian& g, uint64_t key, Eigen::MatrixXf* candidates) {
  const Eigen::Index dim = g.mean.size();
  const Eigen::Index k = candidates->cols();
  Reserve(static_cast<int>(dim), static_cast<int>(k));
  candidates->col(0) = g.mean;
  if (k > 1) {
    FillStandardNormal(key, noise_.data(), static_cast<size_t>(dim * (k - 1)), &scratch_);
    Eigen::Map<const Eigen::MatrixXf> eps(noise_.data(), dim, k - 1);
    candidates->rightCols(k - 1) = (eps.array().colwise() * g.stddev.array()).colwise() + g.mean.array();
  }
  if (low_.size() == dim)
    for (Eigen::Index j = 0; j < k; ++j) candidates->col(j) = candidates->col(j).cwiseMax(low_).cwiseMin(high_);
}

void GaussianSampler::SetBounds(Eigen::VectorXf low, Eigen::VectorXf high) {
  low_ = std::move(low);
  high_ = std::move(high);
}

}  // namespace prism
