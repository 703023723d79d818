#include "common/nn/ddim_sampler.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/util/random.h"

namespace prism {

std::vector<double> SquaredCosineAlphasCumprod(int train_steps) {
  auto abar = [&](double t) {
    const double c = std::cos((t / train_steps + 0.008) / 1.008 * std::numbers::pi / 2);
    return c * c;
  };
  std::vector<double> out(train_steps);
  double prod = 1.0;
  for (int t = 0; t < train_steps; ++t) {
    const double beta = std::min(1.0 - abar(t + 1) / abar(t), 0.999);
    prod *= 1.0 - beta;
    out[t] = prod;
  }
  return out;
}

std::vector<int> DdimTimesteps(int train_steps, int steps) {
  const int ratio = train_steps / steps;
  std::vector<int> t;
  for (int i = steps - 1; i >= 0; --i) t.push_back(i * ratio);
  return t;
}

void DdimStep(const std::vector<double>& ac, int t, int prev_t, const Eigen::MatrixXf& eps, Eigen::MatrixXf* x) {
  const double a_t = ac[t], a_prev = prev_t >= 0 ? ac[prev_t] : 1.0;
  const float s_t = static_cast<float>(std::sqrt(a_t)), n_t = static_cast<float>(std::sqrt(1.0 - a_t));
  const Eigen::MatrixXf x0 = ((x->array() - n_t * eps.array()) / s_t).cwiseMax(-1.0f).cwiseMin(1.0f).matrix();
  *x = static_cast<float>(std::sqrt(a_prev)) * x0 + static_cast<float>(std::sqrt(1.0 - a_prev)) * eps;
}

Status DdimSample(const ConditionalUnet1D& model, const Eigen::Ref<const Eigen::VectorXf>& cond, int train_steps,
                  int steps, uint64_t key, Eigen::MatrixXf* chunk) {
  if (train_steps < 1 || steps < 1 || train_steps % steps != 0)
    return InvalidArgument("ddim: train_steps (" + std::to_string(train_steps) + ") must be a positive multiple of steps (" +
                           std::to_string(steps) + ")");
  const ConditionalUnet1DConfig& c = model.config();
  chunk->resize(c.action_dim, c.horizon);
  NormalScratch scratch;
  FillStandardNormal(DeriveKey({key, 0xD1FF}), chunk->data(), static_cast<size_t>(chunk->size()), &scratch);
  const std::vector<double> ac = SquaredCosineAlphasCumprod(train_steps);
  const std::vector<int> ts = DdimTimesteps(train_steps, steps);
  Eigen::MatrixXf eps;
  for (size_t i = 0; i < ts.size(); ++i) {
    PRISM_RETURN_IF_ERROR(model.Forward(*chunk, static_cast<float>(ts[i]), cond, &eps));
    DdimStep(ac, ts[i], i + 1 < ts.size() ? ts[i + 1] : -1, eps, chunk);
  }
  return Status::Ok();
}

}  // namespace prism
