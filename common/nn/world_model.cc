#include "common/nn/world_model.h"

#include <algorithm>
#include <cmath>

#include "common/nn/model_io.h"
#include "common/nn/safetensors.h"
#include "common/util/file_io.h"

namespace prism {
namespace {

// ImageNet statistics, per RGB channel (the LeWM preprocessing).
constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};

}  // namespace

const char* EncoderPoolName(EncoderPool p) { return p == EncoderPool::kSpatialSoftmax ? "spatial_softmax" : "flatten"; }

StatusOr<WorldModelConfig> WorldModelConfig::ForTask(const std::string& task_dims) {
  WorldModelConfig c;
  if (task_dims == "pusht") c.action_dim = 2;
  else if (task_dims == "cube") c.action_dim = 5;
  else return InvalidArgument("unknown task '" + task_dims + "' (valid: pusht, cube)");
  return c;
}

nlohmann::json WorldModelConfig::ToJson() const {
  nlohmann::json j = {{"family", "prism-jepa-cnn"},
          {"image_size", image_size},
          {"embed_dim", embed_dim},
          {"encoder_channels", encoder_channels},
          {"encoder_kernel", encoder_kernel},
          {"encoder_stride", encoder_stride},
          {"encoder_padding", encoder_padding},
          {"encoder_activation", ActivationName(encoder_activation)},
          {"projector_hidden", projector_hidden},
          {"action_dim", action_dim},
          {"action_block", action_block},
          {"action_hidden", action_hidden},
          {"action_embed", action_embed},
          {"history", history},
          {"predictor_hidden", predictor_hidden},
          {"predictor_depth", predictor_depth}};
  // Only when not the default, so files written before the field existed re-save byte for byte.
  if (encoder_pool != EncoderPool::kFlatten) j["encoder_pool"] = EncoderPoolName(encoder_pool);
  return j;
}

StatusOr<WorldModelConfig> WorldModelConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) return InvalidArgument("world-model config must be a JSON object");
  static const char* kKnown[] = {"family", "image_size", "embed_dim", "encoder_channels", "encoder_kernel",
                                 "encoder_stride", "encoder_padding", "encoder_activation", "encoder_pool", "projector_hidden",
                                 "action_dim", "action_block", "action_hidden", "action_embed", "history",
                                 "predictor_hidden", "predictor_depth"};
  for (const auto& [key, _] : j.items()) {
    bool ok = false;
    for (const char* k : kKnown) ok = ok || key == k;
    if (!ok) return InvalidArgument("world-model config: unknown field '" + key + "'");
  }
  WorldModelConfig c;
  std::string family = "prism-jepa-cnn", act = ActivationName(c.encoder_activation);
  PRISM_RETURN_IF_ERROR(JsonString(j, "family", &family));
  if (family != "prism-jepa-cnn")
    return InvalidArgument("world-model config: family '" + family + "' is not supported (expected prism-jepa-cnn)");
  PRISM_RETURN_IF_ERROR(JsonInt(j, "image_size", &c.image_size));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "embed_dim", &c.embed_dim));
  PRISM_RETURN_IF_ERROR(JsonIntList(j, "encoder_channels", &c.encoder_channels));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "encoder_kernel", &c.encoder_kernel));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "encoder_stride", &c.encoder_stride));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "encoder_padding", &c.encoder_padding, 0));
  PRISM_RETURN_IF_ERROR(JsonString(j, "encoder_activation", &act));
  if (!ParseActivation(act, &c.encoder_activation))
    return InvalidArgument("world-model config: unknown encoder_activation '" + act + "' (gelu, silu, relu)");
  std::string pool = EncoderPoolName(c.encoder_pool);
  PRISM_RETURN_IF_ERROR(JsonString(j, "encoder_pool", &pool));
  if (pool == "spatial_softmax") c.encoder_pool = EncoderPool::kSpatialSoftmax;
  else if (pool != "flatten")
    return InvalidArgument("world-model config: unknown encoder_pool '" + pool + "' (flatten, spatial_softmax)");
  PRISM_RETURN_IF_ERROR(JsonInt(j, "projector_hidden", &c.projector_hidden));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_dim", &c.action_dim));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_block", &c.action_block));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_hidden", &c.action_hidden));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_embed", &c.action_embed));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "history", &c.history));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "predictor_hidden", &c.predictor_hidden));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "predictor_depth", &c.predictor_depth));
  PRISM_RETURN_IF_ERROR(c.Validate());
  return c;
}

Status WorldModelConfig::Validate() const {
  int size = image_size;
  for (size_t i = 0; i < encoder_channels.size(); ++i) {
    if (size + 2 * encoder_padding < encoder_kernel)
      return InvalidArgument("world-model config: image_size " + std::to_string(image_size) + " shrinks below 1 pixel at conv " +
                             std::to_string(i) + "; use a larger image or fewer encoder layers");
    size = (size + 2 * encoder_padding - encoder_kernel) / encoder_stride + 1;
  }
  return Status::Ok();
}

int WorldModelConfig::EncoderMapSize() const {
  int size = image_size;
  for (size_t i = 0; i < encoder_channels.size(); ++i)
    size = (size + 2 * encoder_padding - encoder_kernel) / encoder_stride + 1;
  return size;
}

int WorldModelConfig::EncoderFeatureWidth() const {
  const int c = encoder_channels.empty() ? 3 : encoder_channels.back(), s = EncoderMapSize();
  return encoder_pool == EncoderPool::kSpatialSoftmax ? 2 * c : c * s * s;
}

WorldModel::WorldModel(const WorldModelConfig& c) : config_(c) {
  int in = 3;
  for (int ch : c.encoder_channels) {
    convs_.emplace_back(in, ch, c.encoder_kernel, c.encoder_stride, c.encoder_padding);
    conv_bns_.emplace_back(ch);
    in = ch;
  }
  fc_ = Linear(c.EncoderFeatureWidth(), c.embed_dim);
  proj_in_ = Linear(c.embed_dim, c.projector_hidden);
  proj_bn_ = BatchNorm(c.projector_hidden);
  proj_out_ = Linear(c.projector_hidden, c.embed_dim);
  act_in_ = Linear(c.action_block * c.action_dim, c.action_hidden);
  act_out_ = Linear(c.action_hidden, c.action_embed);
  int pin = c.history * c.embed_dim + c.action_embed;
  for (int i = 0; i < c.predictor_depth; ++i) {
    pred_fc_.emplace_back(pin, c.predictor_hidden);
    pred_norm_.emplace_back(c.predictor_hidden);
    pin = c.predictor_hidden;
  }
  pred_out_ = Linear(c.predictor_hidden, c.embed_dim);
}

std::vector<ParamRef> WorldModel::Params() {
  std::vector<ParamRef> p;
  for (size_t i = 0; i < convs_.size(); ++i) {
    convs_[i].Params("encoder.convs." + std::to_string(i), &p);
    conv_bns_[i].Params("encoder.bns." + std::to_string(i), &p);
  }
  fc_.Params("encoder.fc", &p);
  proj_in_.Params("projector.0", &p);
  proj_bn_.Params("projector.1", &p);
  proj_out_.Params("projector.3", &p);
  act_in_.Params("action_encoder.0", &p);
  act_out_.Params("action_encoder.2", &p);
  for (size_t i = 0; i < pred_fc_.size(); ++i) {
    pred_fc_[i].Params("predictor.blocks." + std::to_string(i) + ".fc", &p);
    pred_norm_[i].Params("predictor.blocks." + std::to_string(i) + ".norm", &p);
  }
  pred_out_.Params("predictor.out", &p);
  return p;
}

int64_t WorldModel::num_params() const { return CountParams(const_cast<WorldModel*>(this)->Params()); }

void WorldModel::PrepareRolloutKernels() {
  const int hist = config_.history * config_.embed_dim;
  first_hist_ = pred_fc_[0].weight.leftCols(hist);
  first_act_ = pred_fc_[0].weight.rightCols(config_.action_embed);
  act_in_k_ = GemmWeight(act_in_.weight);
  act_out_k_ = GemmWeight(act_out_.weight);
  first_hist_fresh_k_.clear();
  for (int n = 1; n <= config_.history; ++n)
    first_hist_fresh_k_.emplace_back(RowMatrixXf(first_hist_.rightCols(n * config_.embed_dim)));
  first_act_k_ = GemmWeight(first_act_);
  pred_fc_k_.clear();
  for (size_t l = 1; l < pred_fc_.size(); ++l) pred_fc_k_.emplace_back(pred_fc_[l].weight);
  pred_out_k_ = GemmWeight(pred_out_.weight);
  pred_norm_gelu_.clear();
  for (const LayerNorm& n : pred_norm_) pred_norm_gelu_.emplace_back(n);
}

StatusOr<WorldModel> WorldModel::Random(const WorldModelConfig& config, uint64_t seed) {
  PRISM_RETURN_IF_ERROR(config.Validate());
  WorldModel m(config);
  RandomInitParams(m.Params(), seed);
  m.PrepareRolloutKernels();
  return m;
}

StatusOr<WorldModel> WorldModel::Load(const std::string& path) {
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile file, SafetensorsFile::Load(path));
  PRISM_ASSIGN_OR_RETURN(nlohmann::json cj, MetadataJson(file, "config"));
  auto config = WorldModelConfig::FromJson(cj);
  if (!config.ok()) return config.status().WithContext("'" + path + "'");
  WorldModel m(*config);
  PRISM_RETURN_IF_ERROR(LoadParams(file, m.Params()));
  m.PrepareRolloutKernels();
  if (file.metadata().count("scaler")) {
    PRISM_ASSIGN_OR_RETURN(nlohmann::json sj, MetadataJson(file, "scaler"));
    auto scaler = ActionScaler::FromJson(sj);
    if (!scaler.ok()) return scaler.status().WithContext("'" + path + "'");
    if (scaler->dim() != config->action_dim)
      return InvalidArgument("'" + path + "': scaler has " + std::to_string(scaler->dim()) + " dims, action_dim is " +
                             std::to_string(config->action_dim));
    m.scaler_ = *scaler;
  }
  return m;
}

Status WorldModel::Save(const std::string& path, const std::map<std::string, std::string>& metadata) const {
  std::map<std::string, std::string> meta = metadata;
  meta["config"] = config_.ToJson().dump();
  meta["format"] = "prism-world-model-v1";
  if (scaler_) meta["scaler"] = scaler_->ToJson().dump();
  return SaveParams(path, const_cast<WorldModel*>(this)->Params(), meta);
}

Status WorldModel::Encode(const Image& image, EncoderWorkspace* ws, Eigen::VectorXf* z) const {
  const int p = config_.image_size;
  if (image.height != p || image.width != p || image.rgb.size() != static_cast<size_t>(p) * p * 3)
    return InvalidArgument("encoder expects a " + std::to_string(p) + "x" + std::to_string(p) + " RGB image, got " +
                           std::to_string(image.height) + "x" + std::to_string(image.width));
  // HWC bytes are exactly a (3 x P*P) column-major matrix: normalise per channel (row).
  ws->input.resize(3, static_cast<Eigen::Index>(p) * p);
  Eigen::Map<const Eigen::Matrix<uint8_t, 3, Eigen::Dynamic>> bytes(image.rgb.data(), 3, ws->input.cols());
  ws->input = bytes.cast<float>();
  for (int c = 0; c < 3; ++c)
    ws->input.row(c) = (ws->input.row(c).array() * (1.0f / 255.0f) - kMean[c]) * (1.0f / kStd[c]);
  int size = p;
  const Eigen::MatrixXf* x = &ws->input;
  Eigen::MatrixXf* bufs[2] = {&ws->a, &ws->b};
  for (size_t i = 0; i < convs_.size(); ++i) {
    Eigen::MatrixXf* y = bufs[i % 2];
    convs_[i].Forward(*x, size, size, &ws->cols, y);
    conv_bns_[i].ForwardInPlace(*y);
    ApplyInPlace(config_.encoder_activation, *y);
    size = convs_[i].OutSize(size);
    x = y;
  }
  if (config_.encoder_pool == EncoderPool::kSpatialSoftmax) {
    // Row c of the (C x HW) map is channel c, column i*S + j its cell (i, j): softmax per row, then the expected
    // cell centre, written [x_0, y_0, x_1, y_1, ...] as PyTorch's (N, C, 2) flattens.
    const int channels = static_cast<int>(x->rows());
    ws->flat.resize(2 * channels);
    for (int c = 0; c < channels; ++c) {
      const float peak = x->row(c).maxCoeff();
      double total = 0, ex = 0, ey = 0;
      for (int i = 0; i < size; ++i)
        for (int j = 0; j < size; ++j) {
          const double e = std::exp(double((*x)(c, i * size + j) - peak));
          total += e;
          ex += e * ((2.0 * j + 1) / size - 1);
          ey += e * ((2.0 * i + 1) / size - 1);
        }
      ws->flat[2 * c] = static_cast<float>(ex / total);
      ws->flat[2 * c + 1] = static_cast<float>(ey / total);
    }
  } else {
    // PyTorch flattens CHW: the transpose of our (C x HW) map, read column-major.
    ws->cols = x->transpose();
    ws->flat = Eigen::Map<const Eigen::VectorXf>(ws->cols.data(), ws->cols.size());
  }
  ws->fc.resize(fc_.out());
  fc_.Forward(ws->flat, ws->fc);
  ws->proj.resize(proj_in_.out());
  proj_in_.Forward(ws->fc, ws->proj);
  proj_bn_.ForwardInPlace(ws->proj);
  GeluInPlace(ws->proj);
  z->resize(proj_out_.out());
  proj_out_.Forward(ws->proj, *z);
  return Status::Ok();
}

void WorldModel::Rollout(const Eigen::Ref<const Eigen::VectorXf>& history,
                         const Eigen::Ref<const Eigen::MatrixXf>& candidates, RolloutWorkspace* ws,
                         Eigen::MatrixXf* final_z, Precision precision) const {
  const Eigen::Index d = config_.embed_dim, hist = config_.history, ph = config_.predictor_hidden;
  const Eigen::Index block = static_cast<Eigen::Index>(config_.action_block) * config_.action_dim;
  const Eigen::Index k = candidates.cols();
  const Eigen::Index horizon = candidates.rows() / block;
  const Eigen::Index steps = k * horizon;
  GemmScratch* scratch = &ws->gemm;

  // Action encoder over every (candidate, step) block at once, in step-major order: column s*K + k is
  // block s of candidate k, so each step's slice of the first layer's action term is one contiguous
  // (hidden x K) matrix that the step's first layer accumulates onto in place. The (H*B*A x K) batch
  // holds block s of candidate k at rows [s*B*A, (s+1)*B*A) of column k; one strided copy reorders it.
  // (Eigen's block assignment runs this element by element with an index division: a plain copy per block.)
  ws->action_blocks.resize(block, steps);
  for (Eigen::Index s = 0; s < horizon; ++s)
    for (Eigen::Index c = 0; c < k; ++c)
      std::copy_n(candidates.data() + c * candidates.outerStride() + s * block, block,
                  ws->action_blocks.data() + (s * k + c) * block);
  ws->action_hidden.resize(act_in_.out(), steps);
  act_in_k_.Multiply(ws->action_blocks, ws->action_hidden, /*accumulate=*/false);
  ws->action_hidden.colwise() += act_in_.bias;
  SiluInPlace(ws->action_hidden);
  ws->action_embed.resize(act_out_.out(), steps);
  act_out_k_.Multiply(ws->action_hidden, ws->action_embed, false);
  ws->action_embed.colwise() += act_out_.bias;
  // The action half of the first predictor layer, for all steps in one GEMM.
  ws->action_proj.resize(ph, steps);
  first_act_k_.Multiply(ws->action_embed, ws->action_proj, false, precision, scratch);

  // Trajectory slots: 0..hist-1 the history (only slot hist-1, z_t, is stored: the residual base of
  // step 0), hist + s the prediction of step s.
  Eigen::MatrixXf& traj = ws->trajectory;
  traj.resize((hist + horizon) * d, k);
  // (A copy per column: Eigen's replicate() indexes with a modulo per element.)
  for (Eigen::Index c = 0; c < k; ++c)
    std::copy_n(history.data() + history.size() - d, d, traj.data() + c * traj.rows() + (hist - 1) * d);
  ws->h1.resize(ph, k);
  ws->first_bias.resize(ph);
  const Eigen::VectorXf& b0 = pred_fc_[0].bias;
  for (Eigen::Index s = 0; s < horizon; ++s) {
    // The first layer's pre-activation of step s, built in place on the step's action term.
    Eigen::Ref<Eigen::MatrixXf> h0 = ws->action_proj.middleCols(s * k, k);
    // The first layer reads the window of slots s .. s+hist-1. Its history slots are the same for every
    // candidate: their term is one matrix-vector product, folded into the layer's bias; only the `fresh`
    // predicted slots need a GEMM.
    const Eigen::Index fresh = std::min(s, hist), shared = hist - fresh;
    const Eigen::VectorXf* bias0 = &b0;
    if (shared > 0) {
      ws->first_bias.noalias() = first_hist_.leftCols(shared * d) * history.segment(s * d, shared * d);
      ws->first_bias += b0;
      bias0 = &ws->first_bias;
    }
    if (fresh > 0)
      first_hist_fresh_k_[fresh - 1].Multiply(traj.data() + (s + shared) * d, traj.rows(), k, h0.data(), ph,
                                              /*accumulate=*/true, precision, scratch);
    BiasLayerNormGeluInPlace(*bias0, pred_norm_gelu_[0], h0);
    const float* cur = h0.data();
    for (size_t l = 1; l < pred_fc_.size(); ++l) {
      // Layers 1.. alternate between the step's action slice (free once layer 0 has read it) and h1.
      float* nxt = (cur == ws->h1.data()) ? h0.data() : ws->h1.data();
      pred_fc_k_[l - 1].Multiply(cur, ph, k, nxt, ph, false, precision, scratch);
      Eigen::Map<Eigen::MatrixXf> out(nxt, ph, k);
      BiasLayerNormGeluInPlace(pred_fc_[l].bias, pred_norm_gelu_[l], out);
      cur = nxt;
    }
    // z_{s+1} = z_s + b_out + W_out h: the residual and bias first, the GEMM accumulates onto them.
    traj.middleRows((hist + s) * d, d) = traj.middleRows((hist + s - 1) * d, d).colwise() + pred_out_.bias;
    pred_out_k_.Multiply(cur, ph, k, traj.data() + (hist + s) * d, traj.rows(), true, precision, scratch);
  }
  *final_z = traj.bottomRows(d);
}

int64_t WorldModel::RolloutFlops(int samples, int horizon) const {
  const int64_t steps = static_cast<int64_t>(samples) * horizon;
  int64_t f = steps * (act_in_.flops_per_sample() + act_out_.flops_per_sample());
  f += steps * 2ll * first_act_.rows() * first_act_.cols();
  // The first layer's history term: a matrix-vector product over the shared history slots, a GEMM
  // over the fresh (predicted) ones (Rollout).
  const int64_t hist = config_.history, slot = 2ll * first_hist_.rows() * config_.embed_dim;
  for (int64_t s = 0; s < horizon; ++s) {
    const int64_t fresh = std::min(s, hist);
    f += (hist - fresh) * slot + static_cast<int64_t>(samples) * fresh * slot;
  }
  for (size_t l = 1; l < pred_fc_.size(); ++l) f += steps * pred_fc_[l].flops_per_sample();
  f += steps * pred_out_.flops_per_sample();
  return f;
}

int64_t WorldModel::EncodeFlops() const {
  int64_t f = 0;
  int size = config_.image_size;
  for (const Conv2d& c : convs_) {
    f += c.flops(size, size);
    size = c.OutSize(size);
  }
  return f + fc_.flops_per_sample() + proj_in_.flops_per_sample() + proj_out_.flops_per_sample();
}

StatusOr<std::string> EncoderDigest(const std::string& wm_path) {
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile file, SafetensorsFile::Load(wm_path));
  uint64_t h = kFnvOffset;
  int count = 0;
  for (const auto& [name, info] : file.tensors()) {  // std::map: sorted by name
    if (name.rfind("encoder.", 0) != 0 && name.rfind("projector.", 0) != 0) continue;
    if (info.dtype != "F32") return InvalidArgument("'" + wm_path + "': tensor " + name + " is " + info.dtype + ", not F32");
    int64_t n = 1;
    for (int64_t d : info.shape) n *= d;
    std::vector<float> v(static_cast<size_t>(n));
    PRISM_RETURN_IF_ERROR(file.ReadF32(name, info.shape, v.data()));
    h = FnvFold(h, name.data(), name.size() + 1);
    h = FnvFold(h, info.shape.data(), info.shape.size() * sizeof(int64_t));
    h = FnvFold(h, v.data(), v.size() * sizeof(float));
    ++count;
  }
  if (count == 0) return InvalidArgument("'" + wm_path + "' has no encoder.* or projector.* tensors");
  return Hex12(h);
}

}  // namespace prism
