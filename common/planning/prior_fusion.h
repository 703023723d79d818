// The planner's initial sampling distribution, per init mode (protocol.md section 1).
//
// Product of Gaussians, per coordinate, with the prior's std scaled by s:
//   tau_pi = sigma_pi^-2,  tau_p = (s * sigma_p)^-2
//   sigma_f^2 = 1 / (tau_pi + tau_p),  mu_f = sigma_f^2 (tau_pi mu_pi + tau_p mu_p)
//   sigma_f clamped below at sigma_floor.
// Limits: s -> inf gives (mu_pi, sigma_pi) (vanilla); sigma_p -> 0 gives
// (mu_p, sigma_floor); equal variances halve the variance.
#pragma once

#include "common/planning/method.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"

namespace prism {

// Writes the fused Gaussian into *out (resized to the prior's size).
// mu_pi is the planner's default mean (0 in every method of the paper).
void FuseProductOfGaussians(const DiagonalGaussian& planner_default, const DiagonalGaussian& prior,
                            float prior_scale, float sigma_floor, DiagonalGaussian* out);

// The initial distribution for `mode`, with mu_pi = *default_mean (null: 0):
//   none        (mu_pi, sigma_pi)
//   warm_start  (mu_p, sigma_pi)                  (mu_pi plays no part)
//   pog         FuseProductOfGaussians((mu_pi, sigma_pi), (mu_p, sigma_p), s, floor)
// `prior` may be null for kNone; otherwise it is required. A non-zero mu_pi is the reference
// stack's warm start across plan calls (PlannerConfig::shift_warm_start).
Status InitialDistribution(InitMode mode, const PlannerConfig& config, int plan_size,
                           const DiagonalGaussian* prior, DiagonalGaussian* out,
                           const Eigen::VectorXf* default_mean = nullptr);

}  // namespace prism
