#include "common/nn/diffusion_policy.h"

#include <cmath>

#include "common/contract/field_reader.h"
#include "common/nn/ddim_sampler.h"
#include "common/nn/model_io.h"
#include "common/nn/safetensors.h"

namespace prism {
namespace {
constexpr float kMinSpan = 1e-4f;
}  // namespace

Status DiffusionPolicyConfig::Validate() const {
  PRISM_RETURN_IF_ERROR(unet.Validate());
  auto bad = [](const std::string& what) { return InvalidArgument("dp config: " + what); };
  if (embed_dim < 1 || unet.cond_dim != 2 * embed_dim)
    return bad("unet.cond_dim (" + std::to_string(unet.cond_dim) + ") must be 2 * embed_dim (" +
               std::to_string(2 * embed_dim) + ")");
  if (execute < 1 || execute > unet.horizon)
    return bad("execute (" + std::to_string(execute) + ") must be in [1, unet.horizon = " + std::to_string(unet.horizon) + "]");
  if (train_steps < 1 || ddim_steps < 1 || train_steps % ddim_steps != 0)
    return bad("train_steps (" + std::to_string(train_steps) + ") must be a positive multiple of ddim_steps (" +
               std::to_string(ddim_steps) + ")");
  return Status::Ok();
}

nlohmann::json DiffusionPolicyConfig::ToJson() const {
  return {{"family", "prism-dp-unet1d"}, {"unet", unet.ToJson()},       {"embed_dim", embed_dim},
          {"execute", execute},          {"train_steps", train_steps}, {"ddim_steps", ddim_steps}};
}

StatusOr<DiffusionPolicyConfig> DiffusionPolicyConfig::FromJson(const nlohmann::json& j) {
  contract::FieldReader r(j, "dp config");
  DiffusionPolicyConfig c;
  const std::string family = r.String("family", 64);
  c.embed_dim = static_cast<int>(r.Int("embed_dim", 1, 65536));
  c.execute = static_cast<int>(r.Int("execute", 1, 4096));
  c.train_steps = static_cast<int>(r.Int("train_steps", 1, 100000));
  c.ddim_steps = static_cast<int>(r.Int("ddim_steps", 1, 100000));
  const nlohmann::json* unet = r.Member("unet");
  PRISM_RETURN_IF_ERROR(r.status());
  if (family != "prism-dp-unet1d") return InvalidArgument("dp config: family must be 'prism-dp-unet1d', got '" + family + "'");
  if (unet == nullptr) return InvalidArgument("dp config: missing 'unet'");
  PRISM_ASSIGN_OR_RETURN(c.unet, ConditionalUnet1DConfig::FromJson(*unet));
  PRISM_RETURN_IF_ERROR(c.Validate());
  return c;
}

StatusOr<ActionRange> ActionRange::Fit(const Eigen::Ref<const Eigen::MatrixXf>& rows) {
  ActionRange r;
  const Eigen::Index a = rows.cols();
  r.min = Eigen::VectorXf::Constant(a, INFINITY);
  r.max = Eigen::VectorXf::Constant(a, -INFINITY);
  bool any = false;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    if (!rows.row(i).allFinite()) continue;
    any = true;
    r.min = r.min.cwiseMin(rows.row(i).transpose());
    r.max = r.max.cwiseMax(rows.row(i).transpose());
  }
  if (!any) return InvalidArgument("action range: no finite action row to fit");
  return r;
}

nlohmann::json ActionRange::ToJson() const {
  return {{"min", std::vector<float>(min.data(), min.data() + min.size())},
          {"max", std::vector<float>(max.data(), max.data() + max.size())}};
}

StatusOr<ActionRange> ActionRange::FromJson(const nlohmann::json& j) {
  auto list = [&](const char* key, Eigen::VectorXf* out) -> Status {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].empty())
      return InvalidArgument(std::string("dp normalizer: '") + key + "' must be a non-empty array of numbers");
    out->resize(static_cast<Eigen::Index>(j[key].size()));
    for (size_t i = 0; i < j[key].size(); ++i) {
      if (!j[key][i].is_number()) return InvalidArgument(std::string("dp normalizer: '") + key + "' holds a non-number");
      (*out)[static_cast<Eigen::Index>(i)] = j[key][i].get<float>();
    }
    return Status::Ok();
  };
  ActionRange r;
  PRISM_RETURN_IF_ERROR(list("min", &r.min));
  PRISM_RETURN_IF_ERROR(list("max", &r.max));
  if (r.min.size() != r.max.size()) return InvalidArgument("dp normalizer: 'min' and 'max' differ in length");
  if (!(r.max.array() >= r.min.array()).all()) return InvalidArgument("dp normalizer: some max < min");
  return r;
}

float ActionRange::Normalise(int d, float a) const {
  const float span = max[d] - min[d];
  if (span < kMinSpan) return 0.0f;
  return 2.0f * (a - min[d]) / span - 1.0f;
}

float ActionRange::Denormalise(int d, float x) const {
  const float span = max[d] - min[d];
  if (span < kMinSpan) return 0.5f * (min[d] + max[d]);
  return min[d] + 0.5f * (x + 1.0f) * span;
}

StatusOr<DiffusionPolicy> DiffusionPolicy::Random(const DiffusionPolicyConfig& config, ActionRange range, uint64_t seed) {
  PRISM_RETURN_IF_ERROR(config.Validate());
  if (range.min.size() != config.unet.action_dim)
    return InvalidArgument("dp: the action range has " + std::to_string(range.min.size()) + " dims, the UNet's action_dim is " +
                           std::to_string(config.unet.action_dim));
  PRISM_ASSIGN_OR_RETURN(ConditionalUnet1D unet, ConditionalUnet1D::Random(config.unet, seed));
  return DiffusionPolicy(config, std::move(unet), std::move(range));
}

StatusOr<DiffusionPolicy> DiffusionPolicy::Load(const std::string& path) {
  auto in_file = [&](const Status& s) { return s.WithContext("'" + path + "'"); };
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile file, SafetensorsFile::Load(path));
  auto format = file.metadata().find("format");
  if (format == file.metadata().end() || format->second != "prism-dp-v1")
    return InvalidArgument("'" + path + "' is not a diffusion-policy file (metadata format must be 'prism-dp-v1', got '" +
                           (format == file.metadata().end() ? std::string("none") : format->second) + "')");
  PRISM_ASSIGN_OR_RETURN(nlohmann::json cj, MetadataJson(file, "config"));
  auto config = DiffusionPolicyConfig::FromJson(cj);
  if (!config.ok()) return in_file(config.status());
  PRISM_ASSIGN_OR_RETURN(nlohmann::json nj, MetadataJson(file, "normalizer"));
  auto range = ActionRange::FromJson(nj);
  if (!range.ok()) return in_file(range.status());
  auto dp = Random(*config, *range, 0);
  if (!dp.ok()) return in_file(dp.status());
  Status loaded = LoadParams(file, dp->unet_.Params());
  if (!loaded.ok()) return in_file(loaded);
  auto wm = file.metadata().find("world_model");
  if (wm != file.metadata().end()) dp->world_model_digest_ = wm->second;
  auto enc = file.metadata().find("world_model_encoder");
  if (enc != file.metadata().end()) dp->encoder_digest_ = enc->second;
  return std::move(*dp);
}

Status DiffusionPolicy::Act(const Eigen::Ref<const Eigen::VectorXf>& z, const Eigen::Ref<const Eigen::VectorXf>& z_goal,
                            uint64_t key, Eigen::MatrixXf* actions) const {
  const int d = config_.embed_dim, a = config_.unet.action_dim;
  if (z.size() != d || z_goal.size() != d)
    return InvalidArgument("dp: embeddings must have " + std::to_string(d) + " values, got " + std::to_string(z.size()) +
                           " and " + std::to_string(z_goal.size()));
  Eigen::VectorXf cond(2 * d);
  cond << z, z_goal;
  Eigen::MatrixXf chunk;
  PRISM_RETURN_IF_ERROR(DdimSample(unet_, cond, config_.train_steps, config_.ddim_steps, key, &chunk));
  actions->resize(a, config_.execute);
  for (int t = 0; t < config_.execute; ++t)
    for (int i = 0; i < a; ++i) (*actions)(i, t) = range_.Denormalise(i, chunk(i, t));
  return Status::Ok();
}

}  // namespace prism
