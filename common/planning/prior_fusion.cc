#include "common/planning/prior_fusion.h"

namespace prism {

void FuseProductOfGaussians(const DiagonalGaussian& d, const DiagonalGaussian& p, float prior_scale,
                            float sigma_floor, DiagonalGaussian* out) {
  const Eigen::ArrayXf tau_pi = d.stddev.array().square().inverse();
  const Eigen::ArrayXf tau_p = (prior_scale * p.stddev.array()).square().inverse();
  const Eigen::ArrayXf var_f = (tau_pi + tau_p).inverse();
  out->mean = (var_f * (tau_pi * d.mean.array() + tau_p * p.mean.array())).matrix();
  out->stddev = var_f.sqrt().max(sigma_floor).matrix();
}

Status InitialDistribution(InitMode mode, const PlannerConfig& config, int plan_size,
                           const DiagonalGaussian* prior, DiagonalGaussian* out, const Eigen::VectorXf* default_mean) {
  if (default_mean != nullptr && default_mean->size() != plan_size)
    return InvalidArgument("default mean has " + std::to_string(default_mean->size()) + " values, the plan has " +
                           std::to_string(plan_size) + " (H*B*A)");
  DiagonalGaussian def{default_mean ? *default_mean : Eigen::VectorXf::Zero(plan_size),
                       Eigen::VectorXf::Constant(plan_size, config.sigma_pi)};
  if (mode == InitMode::kNone) {
    *out = std::move(def);
    return Status::Ok();
  }
  if (prior == nullptr)
    return FailedPrecondition(std::string("init mode '") + std::string(InitModeName(mode)) +
                              "' needs an action prior, but none was given");
  if (prior->mean.size() != plan_size || prior->stddev.size() != plan_size)
    return InvalidArgument("prior has " + std::to_string(prior->mean.size()) + " values, the plan has " +
                           std::to_string(plan_size) + " (H*B*A)");
  if (mode == InitMode::kWarmStart) {
    out->mean = prior->mean;
    out->stddev = def.stddev;
    return Status::Ok();
  }
  FuseProductOfGaussians(def, *prior, config.prior_scale, config.sigma_floor, out);
  return Status::Ok();
}

}  // namespace prism
