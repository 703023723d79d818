// DiffusionPolicy: the loaded `dp.safetensors` of issue 13 — a goal-conditioned diffusion policy over
// action chunks on the frozen world model's embeddings (Chi et al. 2023's conditional UNet1D + DDIM).
//
//   condition  c = [z_t ; z_g]                 (2D values: the world model's embeddings of the current and
//                                              goal observations, the prior head's inputs)
//   sample     x = DDIM_ddim_steps(UNet, c, key) in [-1, 1]^(A x horizon)  (common/nn/ddim_sampler.h)
//   actions    a = min + (x + 1) / 2 * (max - min), per action dimension (DP's "limits" normaliser);
//              the first `execute` columns are returned (the chunk is predicted a little longer, `horizon`,
//              because the UNet needs horizon divisible by 2^(levels - 1); the rest is discarded)
//
// File: the UNet's tensors under their PyTorch names (conditional_unet1d.h) and the metadata
//   format     "prism-dp-v1"
//   config     {"family": "prism-dp-unet1d", "unet": {...}, "embed_dim": D, "execute": n,
//               "train_steps": 100, "ddim_steps": 10}
//   normalizer {"min": [A values], "max": [A values]}  (a dimension with max - min < 1e-4 maps to its midpoint)
//   world_model  the FileDigest of the wm.safetensors whose embeddings it was trained on (checked by the
//                model bundle: a dp file is only valid with its own world model)
// Loading is strict: a missing or extra tensor, a wrong shape, a config the UNet refuses, cond_dim != 2D or
// execute > horizon are errors naming the file.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/nn/conditional_unet1d.h"
#include "common/util/status.h"

namespace prism {

struct DiffusionPolicyConfig {
  ConditionalUnet1DConfig unet;  // unet.cond_dim must be 2 * embed_dim
  int embed_dim = 64;            // D of the world model
  int execute = 25;              // env steps returned per call (<= unet.horizon)
  int train_steps = 100;         // DDPM steps of the schedule
  int ddim_steps = 10;           // inference steps (train_steps must be a multiple)

  Status Validate() const;
  static StatusOr<DiffusionPolicyConfig> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
};

// DP's "limits" normaliser: per dimension, [min, max] <-> [-1, 1].
struct ActionRange {
  Eigen::VectorXf min, max;
  static StatusOr<ActionRange> Fit(const Eigen::Ref<const Eigen::MatrixXf>& rows);  // N x A, NaN rows ignored
  static StatusOr<ActionRange> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
  float Normalise(int dim, float a) const;
  float Denormalise(int dim, float x) const;
};

class DiffusionPolicy {
 public:
  static StatusOr<DiffusionPolicy> Random(const DiffusionPolicyConfig& config, ActionRange range, uint64_t seed);
  static StatusOr<DiffusionPolicy> Load(const std::string& path);

  const DiffusionPolicyConfig& config() const { return config_; }
  const ActionRange& range() const { return range_; }
  const ConditionalUnet1D& unet() const { return unet_; }
  const std::string& world_model_digest() const { return world_model_digest_; }
  // EncoderDigest (world_model.h) of that world model: metadata "world_model_encoder"; empty in files written
  // before 2026-12-21, which are checked against the whole file's digest instead.
  const std::string& encoder_digest() const { return encoder_digest_; }
  int64_t num_params() const { return unet_.num_params(); }

  // Raw env actions (A x execute) for embeddings z, z_goal (D values each); a pure function of the inputs
  // and `key`.
  Status Act(const Eigen::Ref<const Eigen::VectorXf>& z, const Eigen::Ref<const Eigen::VectorXf>& z_goal, uint64_t key,
             Eigen::MatrixXf* actions) const;

 private:
  DiffusionPolicy(DiffusionPolicyConfig config, ConditionalUnet1D unet, ActionRange range)
      : config_(std::move(config)), unet_(std::move(unet)), range_(std::move(range)) {}
  DiffusionPolicyConfig config_;
  ConditionalUnet1D unet_;
  ActionRange range_;
  std::string world_model_digest_;
  std::string encoder_digest_;
};

}  // namespace prism
