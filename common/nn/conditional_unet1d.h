// The Diffusion Policy's noise predictor (Chi et al. 2023, ConditionalUnet1D) at inference, in Eigen,
// with the PyTorch module's parameter names so a state_dict loads as it is (issue 13).
//
//   eps = UNet(x_k, k, c):  x_k noisy action chunk (A x T, column t = step t), k diffusion step, c the global
//   condition ([z_t ; z_g], the frozen world model's embeddings: cond_dim = 2D values)
//
//   step embedding  s = Linear(4E -> E)(Mish(Linear(E -> 4E)(Sinusoidal_E(k))))    diffusion_step_encoder.{1,3}
//   g = [s ; c]                                                                    (E + cond_dim values)
//   down level i (in_out = (A, d0), (d0, d1), ...):  ResBlock(din, dout), ResBlock(dout, dout), keep h_i,
//                   Conv1d(dout, dout, 3, stride 2, pad 1) except at the last level      down_modules.i.{0,1,2}
//   mid            ResBlock(dL, dL) x 2                                                  mid_modules.{0,1}
//   up level j (reversed in_out[1:]): cat(x, h.pop()) -> ResBlock(2 dout, din), ResBlock(din, din),
//                   ConvTranspose1d(din, din, 4, stride 2, pad 1) except at the last     up_modules.j.{0,1,2}
//   final          Conv1dBlock(d0, d0) -> Conv1d(d0, A, 1)                                final_conv.{0,1}
//   ResBlock(in, out): h = Conv1dBlock(in, out)(x); h = FiLM(h; Linear(Mish(g)) -> (scale, bias));
//                   h = Conv1dBlock(out, out)(h); return h + (in == out ? x : Conv1d(in, out, 1)(x))
//   Conv1dBlock(in, out) = Mish(GroupNorm(groups, out)(Conv1d(in, out, kernel, pad kernel / 2)(x)))
//
// T must be divisible by 2^(levels - 1) so the skips line up (the chunk is padded up to it; see the policy).
// Forward allocates its intermediates (one call per denoising step, 10 per chunk: not the planner's hot path).
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/nn/layers.h"
#include "common/nn/layers_1d.h"
#include "common/util/status.h"

namespace prism {

struct ConditionalUnet1DConfig {
  int action_dim = 2;                      // A
  int horizon = 28;                        // T: predicted steps per chunk
  int cond_dim = 128;                      // global condition size (2D)
  int step_embed = 64;                     // E
  std::vector<int> down_dims = {32, 64, 128};  // the shipped default: 1.3 M parameters (docs/MODELS.md, "Diffusion Policy")
  int kernel = 5;
  int groups = 8;

  // Sizes positive, kernel odd, every down_dim divisible by groups, horizon divisible by 2^(levels-1).
  Status Validate() const;
  static StatusOr<ConditionalUnet1DConfig> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
};

class ConditionalUnet1D {
 public:
  static StatusOr<ConditionalUnet1D> Random(const ConditionalUnet1DConfig& config, uint64_t seed);

  const ConditionalUnet1DConfig& config() const { return config_; }
  int64_t num_params() const;
  // PyTorch state_dict order and names.
  std::vector<ParamRef> Params();

  // x: (A x T) the noisy chunk; step: the diffusion step k; cond: cond_dim values. Writes eps (A x T).
  Status Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, float step, const Eigen::Ref<const Eigen::VectorXf>& cond,
                 Eigen::MatrixXf* eps) const;

 private:
  struct Conv1dBlock {
    Conv1d conv;
    GroupNorm norm;
    void Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols, Eigen::MatrixXf* y) const;
  };
  struct ResBlock {
    Conv1dBlock block0, block1;
    Linear cond_encoder;  // Mish then Linear(cond, 2 * out): scale = first out values, bias = the rest
    bool has_residual_conv = false;
    Conv1d residual_conv;
    void Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, const Eigen::VectorXf& mish_g, Eigen::MatrixXf* y) const;
    void Params(const std::string& prefix, std::vector<ParamRef>* out);
  };
  struct Level {
    ResBlock res0, res1;
    bool has_resample = false;
    Conv1d down;            // down levels
    ConvTranspose1d up;     // up levels
  };

  explicit ConditionalUnet1D(const ConditionalUnet1DConfig& config);
  static ResBlock MakeRes(int in, int out, int cond, int k, int groups);

  ConditionalUnet1DConfig config_;
  Linear step_fc0_, step_fc1_;
  std::vector<Level> down_, up_;
  ResBlock mid0_, mid1_;
  Conv1dBlock final_block_;
  Conv1d final_conv_;
};

}  // namespace prism
