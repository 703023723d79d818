#include "common/planning/action_scaler.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace prism {

ActionScaler::ActionScaler(Eigen::VectorXf mean, Eigen::VectorXf scale)
    : mean_(std::move(mean)), scale_(std::move(scale)) {}

ActionScaler ActionScaler::Identity(int dim) {
  return ActionScaler(Eigen::VectorXf::Zero(dim), Eigen::VectorXf::Ones(dim));
}

StatusOr<ActionScaler> ActionScaler::Fit(const Eigen::Ref<const Eigen::MatrixXf>& rows) {
  const Eigen::Index a = rows.cols();
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(a), sum_sq = Eigen::VectorXd::Zero(a);
  Eigen::Index n = 0;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (!rows.row(r).array().isFinite().all()) continue;
    const Eigen::VectorXd x = rows.row(r).transpose().cast<double>();
    sum += x;
    sum_sq += x.cwiseProduct(x);
    ++n;
  }
  if (n == 0) return InvalidArgument("ActionScaler::Fit: no finite action row among " + std::to_string(rows.rows()));
  const Eigen::VectorXd mean = sum / static_cast<double>(n);
  Eigen::VectorXd var = (sum_sq / static_cast<double>(n) - mean.cwiseProduct(mean)).cwiseMax(0.0);
  Eigen::VectorXf scale = var.cwiseSqrt().cast<float>();
  for (Eigen::Index i = 0; i < a; ++i)
    if (!(scale[i] > 1e-12f)) scale[i] = 1.0f;
  return ActionScaler(mean.cast<float>(), scale);
}

void ActionScaler::Transform(float* actions, Eigen::Index count) const {
  Eigen::Map<Eigen::MatrixXf> m(actions, dim(), count);
  m = ((m.array().colwise() - mean_.array()).colwise() / scale_.array()).matrix();
}

void ActionScaler::Inverse(float* actions, Eigen::Index count) const {
  Eigen::Map<Eigen::MatrixXf> m(actions, dim(), count);
  m = ((m.array().colwise() * scale_.array()).colwise() + mean_.array()).matrix();
}

nlohmann::json ActionScaler::ToJson() const {
  return {{"mean", std::vector<float>(mean_.data(), mean_.data() + mean_.size())},
          {"scale", std::vector<float>(scale_.data(), scale_.data() + scale_.size())}};
}

StatusOr<ActionScaler> ActionScaler::FromJson(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("mean") || !j.contains("scale") || !j["mean"].is_array() ||
      !j["scale"].is_array())
    return InvalidArgument("action scaler must be {\"mean\": [...], \"scale\": [...]}, got " + j.dump());
  std::vector<float> mean, scale;
  try {
    mean = j["mean"].get<std::vector<float>>();
    scale = j["scale"].get<std::vector<float>>();
  } catch (const std::exception& e) {
    return InvalidArgument(std::string("action scaler values must be numbers: ") + e.what());
  }
  if (mean.size() != scale.size() || mean.empty())
    return InvalidArgument("action scaler mean and scale must be non-empty and of equal length");
  for (float s : scale)
    if (!(s > 0) || !std::isfinite(s)) return InvalidArgument("action scaler scale must be finite and > 0");
  return ActionScaler(Eigen::Map<Eigen::VectorXf>(mean.data(), mean.size()),
                      Eigen::Map<Eigen::VectorXf>(scale.data(), scale.size()));
}

}  // namespace prism
