// The PRISM action-prior head g (paper appendix B; protocol.md section 2):
//   [z_t ; z_g] (2D) -> Linear(2D, 512) -> GELU -> Linear(512, 512) -> GELU -> Linear(512, 2*H*B*A)
//   mu_p = first half, sigma_p = softplus(second half) + 0.05, both (H, B, A) row-major,
// i.e. exactly the flattened plan layout of planner.h. Tensor names are those of a
// PyTorch nn.Sequential called "net": net.0, net.2, net.4.
//
// The file also carries the action StandardScaler the head was trained with
// (metadata "scaler"), which is the scaler the planner de-normalises with.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/nn/layers.h"
#include "common/planning/action_scaler.h"
#include "common/planning/planner.h"
#include "common/util/status.h"

namespace prism {

struct PriorHeadConfig {
  int embed_dim = 64;  // D
  int horizon = 5;     // H
  int action_block = 5;  // B
  int action_dim = 2;  // A
  int hidden = 512;
  float sigma_min = 0.05f;  // the softplus floor

  int output_size() const { return horizon * action_block * action_dim; }
  static StatusOr<PriorHeadConfig> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
};

struct PriorWorkspace {
  Eigen::VectorXf input, h0, h1, out;
};

class PriorHead {
 public:
  static StatusOr<PriorHead> Random(const PriorHeadConfig& config, uint64_t seed);
  static StatusOr<PriorHead> Load(const std::string& path);
  Status Save(const std::string& path, const std::map<std::string, std::string>& metadata = {}) const;

  const PriorHeadConfig& config() const { return config_; }
  const ActionScaler& scaler() const { return scaler_; }
  void set_scaler(ActionScaler s) { scaler_ = std::move(s); }
  int64_t num_params() const;
  int64_t Flops() const;

  // (mu_p, sigma_p) for the current and goal embeddings (D values each).
  void Forward(const Eigen::Ref<const Eigen::VectorXf>& z, const Eigen::Ref<const Eigen::VectorXf>& z_goal,
               PriorWorkspace* ws, DiagonalGaussian* out) const;

  std::vector<ParamRef> Params();

 private:
  explicit PriorHead(const PriorHeadConfig& config);
  PriorHeadConfig config_;
  Linear l0_, l1_, l2_;
  ActionScaler scaler_;
};

}  // namespace prism
