// SIGReg (the LeWM regulariser): pushes a batch of embeddings towards an
// isotropic standard Gaussian by comparing, along random unit directions, the
// empirical characteristic function of the projections with exp(-t^2 / 2).
//
//   for M random unit directions u (fresh every call), projections x = Z u;
//   for K knots t in [0, t_max]: ecf(t) = (mean cos(t x), mean sin(t x));
//   err(t) = (mean cos - exp(-t^2/2))^2 + (mean sin)^2;
//   statistic = N * sum_t w_t exp(-t^2/2) err(t)  (trapezoid weights w_t), mean over directions.
#pragma once

#include <torch/torch.h>

namespace prism::train {

struct SigRegOptions {
  int directions = 1024;
  int knots = 17;
  double t_max = 3.0;
};

// z: (N, D). Directions are drawn from `generator`'s stream (torch::randn with the global seed).
torch::Tensor SigReg(const torch::Tensor& z, const SigRegOptions& options = {});

}  // namespace prism::train
