// ActionScaler: per-dimension standardisation of env actions (scikit-learn's
// StandardScaler semantics: population std, a zero std becomes 1, rows with any
// NaN are ignored when fitting). Planners work in the scaled space; actions are
// inverse-transformed before they reach the simulator.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "common/util/status.h"

namespace prism {

class ActionScaler {
 public:
  ActionScaler() = default;
  ActionScaler(Eigen::VectorXf mean, Eigen::VectorXf scale);
  static ActionScaler Identity(int dim);

  // Fits on actions given as rows (N x A). Fails if no row is free of NaN.
  static StatusOr<ActionScaler> Fit(const Eigen::Ref<const Eigen::MatrixXf>& rows);

  int dim() const { return static_cast<int>(mean_.size()); }
  const Eigen::VectorXf& mean() const { return mean_; }
  const Eigen::VectorXf& scale() const { return scale_; }

  // In place on actions stored as consecutive A-vectors (the flattened plan layout).
  void Transform(float* actions, Eigen::Index count) const;
  void Inverse(float* actions, Eigen::Index count) const;

  nlohmann::json ToJson() const;  // {"mean": [...], "scale": [...]}
  static StatusOr<ActionScaler> FromJson(const nlohmann::json& j);

 private:
  Eigen::VectorXf mean_;
  Eigen::VectorXf scale_;
};

}  // namespace prism
