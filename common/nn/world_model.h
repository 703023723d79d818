// The JEPA world model at plan time: a frozen image encoder h (pixels -> z) and an
// action-conditioned predictor f that rolls z forward one block (B env steps) at a time.
//
//   encoder    image (P x P x 3, uint8) -> ImageNet-normalised -> [Conv2d -> BatchNorm -> act] x L
//              -> pool -> fc -> projector (Linear -> BatchNorm1d -> GELU -> Linear) -> z in R^D
//              pool "flatten" (the default): the C x S x S map flattened in CHW order, as PyTorch;
//              pool "spatial_softmax" (keypoints, Levine et al. 2016): per channel c, p_c = softmax of its S x S
//              map over positions, and the expected coordinates x_c = sum p_c(i, j) u_j, y_c = sum p_c(i, j) u_i
//              with u_k = (2k + 1) / S - 1 the cell centres in [-1, 1]; the fc reads [x_0, y_0, x_1, y_1, ...] (2C).
//              The coordinates move continuously with what a channel tracks, so a frame with an object moved
//              part of the way is part of the way in the features (the flattened map only changes cells).
//   action     one block of B*A normalised actions -> Linear -> SiLU -> Linear -> e in R^E
//   predictor  x = [z_{t-h+1}, ..., z_t, e_t] -> [Linear -> LayerNorm -> GELU] x depth -> Linear -> dz
//              z_{t+1} = z_t + dz   (residual: the predictor learns the change)
//
// Every size is in WorldModelConfig, stored as JSON in the safetensors metadata
// under "config"; tensor names follow the equivalent PyTorch module's state_dict.
// The rollout is batched over K candidates: one GEMM per layer per step, and the
// workspace is reused, so a warmed-up rollout does not allocate.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/nn/layers.h"
#include "common/nn/small_gemm.h"
#include "common/planning/action_scaler.h"
#include "common/util/image.h"
#include "common/util/status.h"

namespace prism {

// What the encoder does with its last feature map before the fc (see the top of this file).
enum class EncoderPool { kFlatten, kSpatialSoftmax };
const char* EncoderPoolName(EncoderPool p);

struct WorldModelConfig {
  int image_size = 64;  // P: square RGB input
  int embed_dim = 64;   // D
  std::vector<int> encoder_channels = {16, 32, 64, 128};
  int encoder_kernel = 4;
  int encoder_stride = 2;
  int encoder_padding = 1;
  Activation encoder_activation = Activation::kSilu;
  EncoderPool encoder_pool = EncoderPool::kFlatten;  // JSON "encoder_pool"; written only when not the default
  int projector_hidden = 512;
  int action_dim = 2;     // A: env action dimension
  int action_block = 5;   // B: env steps per predictor step (frame-skip)
  int action_hidden = 64;
  int action_embed = 32;  // E
  int history = 3;        // h: embeddings the predictor sees
  int predictor_hidden = 192;
  int predictor_depth = 2;

  // Default sizes for a task's action dimension: "pusht" (A = 2) or "cube" (A = 5).
  static StatusOr<WorldModelConfig> ForTask(const std::string& task_dims);
  static StatusOr<WorldModelConfig> FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
  Status Validate() const;
  // The last conv map's side S and the fc's input width (C*S*S flattened, 2C for keypoints).
  int EncoderMapSize() const;
  int EncoderFeatureWidth() const;
};

// Scratch buffers for one thread's rollouts; sized on first use.
struct RolloutWorkspace {
  // Per (step, candidate) column, step-major: column s*K + k is step s of candidate k.
  Eigen::MatrixXf action_blocks, action_hidden, action_embed, action_proj;
  // ((history + H) * D) x K: slot j = rows [j*D, (j+1)*D). After Rollout, slot history + s holds every candidate's
  // predicted embedding after block s + 1 (s = 0..H-1; the last is final_z), which a caller may read.
  Eigen::MatrixXf trajectory;
  Eigen::MatrixXf h1;          // predictor activations (hidden x K); layer 0 runs in action_proj's slice
  Eigen::VectorXf first_bias;  // hidden: the first layer's bias plus the step's history term (shared by all candidates)
  GemmScratch gemm;            // bf16 rollouts: activations rounded for the GEMMs
};

struct EncoderWorkspace {
  Eigen::MatrixXf input, cols, a, b;
  Eigen::VectorXf flat, fc, proj;
};

class WorldModel {
 public:
  // Random PyTorch-like initialisation (for benchmarks and tests).
  static StatusOr<WorldModel> Random(const WorldModelConfig& config, uint64_t seed);
  // Loads config (metadata "config") and weights; strict about names, dtypes and shapes.
  static StatusOr<WorldModel> Load(const std::string& path);
  // Writes config and weights; `metadata` adds entries such as "provenance".
  Status Save(const std::string& path, const std::map<std::string, std::string>& metadata = {}) const;

  const WorldModelConfig& config() const { return config_; }
  int embed_dim() const { return config_.embed_dim; }
  int64_t num_params() const;

  // z = h(image). The image must be image_size x image_size.
  Status Encode(const Image& image, EncoderWorkspace* ws, Eigen::VectorXf* z) const;

  // Rolls K candidates forward H = candidates.rows() / (B*A) blocks from the
  // history (h*D values, oldest first) and writes each final embedding into
  // final_z (D x K, resized). The predictor's GEMMs (and the action half of its first layer) run at
  // `precision` where the CPU has it (small_gemm.h; RolloutPrecision says what ran); the action
  // encoder, LayerNorm, GELU and the residual sums are always fp32.
  void Rollout(const Eigen::Ref<const Eigen::VectorXf>& history, const Eigen::Ref<const Eigen::MatrixXf>& candidates,
               RolloutWorkspace* ws, Eigen::MatrixXf* final_z, Precision precision = Precision::kFp32) const;
  // The precision a rollout asked for `requested` runs at on this CPU and GEMM backend.
  Precision RolloutPrecision(Precision requested) const { return pred_out_k_.EffectivePrecision(requested); }

  // Multiply-add FLOPs (2 per MAC) of the GEMMs in one Rollout / one Encode.
  int64_t RolloutFlops(int samples, int horizon) const;
  int64_t EncodeFlops() const;

  std::vector<ParamRef> Params();

  // The action StandardScaler the model was trained with (metadata "scaler"), if stored.
  const std::optional<ActionScaler>& scaler() const { return scaler_; }
  void set_scaler(ActionScaler s) { scaler_ = std::move(s); }

 private:
  explicit WorldModel(const WorldModelConfig& config);
  // Splits the first predictor layer into its [history | action] column blocks and prepares every
  // rollout weight for small_gemm.h; called once the weights are final (Load, Random).
  void PrepareRolloutKernels();

  WorldModelConfig config_;
  std::vector<Conv2d> convs_;
  std::vector<BatchNorm> conv_bns_;
  Linear fc_;
  Linear proj_in_;
  BatchNorm proj_bn_;
  Linear proj_out_;
  Linear act_in_, act_out_;
  std::vector<Linear> pred_fc_;
  std::vector<LayerNorm> pred_norm_;
  std::vector<LayerNormGelu> pred_norm_gelu_;  // pred_norm_ prepared for the fused kernel
  Linear pred_out_;
  RowMatrixXf first_hist_, first_act_;  // pred_fc_[0].weight split into [history | action] columns
  GemmWeight act_in_k_, act_out_k_, first_act_k_, pred_out_k_;
  // first_hist_fresh_k_[n-1]: the columns of first_hist_ that read the last n history slots
  std::vector<GemmWeight> first_hist_fresh_k_;
  std::vector<GemmWeight> pred_fc_k_;  // layers 1.. of the predictor
  std::optional<ActionScaler> scaler_;
};

// The digest (12 hex digits, FNV-1a) of the part of a world-model file that maps an image to z: the names, shapes
// and bytes of its encoder.* and projector.* tensors. Files that differ only in the predictor or the action encoder
// (e.g. the aggregation rounds, which fine-tune those behind a frozen encoder) have the same encoder digest, so
// what was trained on their embeddings (a diffusion policy, a prior head) is valid for all of them.
StatusOr<std::string> EncoderDigest(const std::string& wm_path);

}  // namespace prism
