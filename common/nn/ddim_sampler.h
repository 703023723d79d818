// The diffusion policy's noise schedule and DDIM sampler (issue 13), the same maths as the libtorch trainer's:
//
//   squared-cosine schedule (Nichol & Dhariwal 2021), T train steps:
//     abar(t) = cos(((t / T) + 0.008) / 1.008 * pi / 2)^2,  beta_t = min(1 - abar(t + 1) / abar(t), 0.999),
//     alphas_cumprod[t] = prod_{s <= t} (1 - beta_s)
//   DDIM (Song et al. 2021), eta = 0, N inference steps, "leading" spacing: ratio = T / N,
//     timesteps (N - 1) * ratio, ..., ratio, 0; from x_t with eps = model(x_t, t):
//     x0 = clip((x_t - sqrt(1 - a_t) eps) / sqrt(a_t), -1, 1)          a_t = alphas_cumprod[t]
//     x_prev = sqrt(a_prev) x0 + sqrt(1 - a_prev) eps                   a_prev = alphas_cumprod[t - ratio], or 1 at the end
//   The start x_T is standard normal from a counter-based stream (common/util/random.h), so a sample is a pure
//   function of (model, condition, key).
#pragma once

#include <vector>

#include "common/nn/conditional_unet1d.h"
#include "common/util/status.h"

namespace prism {

// alphas_cumprod of the squared-cosine schedule with `train_steps` steps.
std::vector<double> SquaredCosineAlphasCumprod(int train_steps);
// The DDIM timesteps, first to last; train_steps must be a multiple of steps.
std::vector<int> DdimTimesteps(int train_steps, int steps);

// One deterministic DDIM update of x (in place) given the model's eps at timestep t.
void DdimStep(const std::vector<double>& alphas_cumprod, int t, int prev_t, const Eigen::MatrixXf& eps,
              Eigen::MatrixXf* x);

// A full sample: x_T ~ N(0, I) from `key`, then the DDIM steps; writes the (A x T) chunk in the model's
// normalised action space.
Status DdimSample(const ConditionalUnet1D& model, const Eigen::Ref<const Eigen::VectorXf>& cond, int train_steps,
                  int steps, uint64_t key, Eigen::MatrixXf* chunk);

}  // namespace prism
