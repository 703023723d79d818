// GaussianSampler: K candidates around a diagonal Gaussian, candidate 0 = the mean.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "common/planning/planner.h"
#include "common/util/random.h"

namespace prism {

class GaussianSampler {
 public:
  // Sizes the buffers for `samples` candidates of `dim` values.
  void Reserve(int dim, int samples);

  // Fills candidates (dim x K) with column 0 = mean and column k = mean + std .* eps_k,
  // eps drawn from the counter stream `key`. Does not allocate after Reserve.
  void Sample(const DiagonalGaussian& g, uint64_t key, Eigen::MatrixXf* candidates);

  // Optional box: after sampling, every candidate (column 0 included) is clamped
  // coordinate-wise into [low, high] (dim values each), as MuJoCo MPC clamps sampled
  // controls to their ranges. Then the world model only scores actions the simulator
  // can execute, and a mean averaged from candidates stays inside the box.
  // Empty vectors remove the box.
  void SetBounds(Eigen::VectorXf low, Eigen::VectorXf high);

 private:
  Eigen::VectorXf low_, high_;  // empty = unbounded
  Eigen::VectorXf noise_;
  NormalScratch scratch_;
};

}  // namespace prism
