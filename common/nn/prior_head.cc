#include "common/nn/prior_head.h"

#include "common/nn/model_io.h"

namespace prism {

StatusOr<PriorHeadConfig> PriorHeadConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) return InvalidArgument("prior-head config must be a JSON object");
  for (const auto& [key, _] : j.items())
    if (key != "family" && key != "embed_dim" && key != "horizon" && key != "action_block" &&
        key != "action_dim" && key != "hidden" && key != "sigma_min")
      return InvalidArgument("prior-head config: unknown field '" + key + "'");
  PriorHeadConfig c;
  PRISM_RETURN_IF_ERROR(JsonInt(j, "embed_dim", &c.embed_dim));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "horizon", &c.horizon));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_block", &c.action_block));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "action_dim", &c.action_dim));
  PRISM_RETURN_IF_ERROR(JsonInt(j, "hidden", &c.hidden));
  if (j.contains("sigma_min")) {
    if (!j["sigma_min"].is_number() || !(j["sigma_min"].get<float>() >= 0))
      return InvalidArgument("prior-head config: sigma_min must be a number >= 0");
    c.sigma_min = j["sigma_min"].get<float>();
  }
  return c;
}

nlohmann::json PriorHeadConfig::ToJson() const {
  return {{"family", "prism-prior-mlp"}, {"embed_dim", embed_dim}, {"horizon", horizon},
          {"action_block", action_block}, {"action_dim", action_dim}, {"hidden", hidden},
          {"sigma_min", sigma_min}};
}

PriorHead::PriorHead(const PriorHeadConfig& c)
    : config_(c), l0_(2 * c.embed_dim, c.hidden), l1_(c.hidden, c.hidden), l2_(c.hidden, 2 * c.output_size()),
      scaler_(ActionScaler::Identity(c.action_dim)) {}

std::vector<ParamRef> PriorHead::Params() {
  std::vector<ParamRef> p;
  l0_.Params("net.0", &p);
  l1_.Params("net.2", &p);
  l2_.Params("net.4", &p);
  return p;
}

int64_t PriorHead::num_params() const { return CountParams(const_cast<PriorHead*>(this)->Params()); }
int64_t PriorHead::Flops() const { return l0_.flops_per_sample() + l1_.flops_per_sample() + l2_.flops_per_sample(); }

StatusOr<PriorHead> PriorHead::Random(const PriorHeadConfig& config, uint64_t seed) {
  PriorHead h(config);
  RandomInitParams(h.Params(), seed);
  return h;
}

StatusOr<PriorHead> PriorHead::Load(const std::string& path) {
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile file, SafetensorsFile::Load(path));
  PRISM_ASSIGN_OR_RETURN(nlohmann::json cj, MetadataJson(file, "config"));
  auto config = PriorHeadConfig::FromJson(cj);
  if (!config.ok()) return config.status().WithContext("'" + path + "'");
  PriorHead h(*config);
  PRISM_RETURN_IF_ERROR(LoadParams(file, h.Params()));
  PRISM_ASSIGN_OR_RETURN(nlohmann::json sj, MetadataJson(file, "scaler"));
  auto scaler = ActionScaler::FromJson(sj);
  if (!scaler.ok()) return scaler.status().WithContext("'" + path + "'");
  if (scaler->dim() != config->action_dim)
    return InvalidArgument("'" + path + "': scaler has " + std::to_string(scaler->dim()) +
                           " dims, the head's action_dim is " + std::to_string(config->action_dim));
  h.scaler_ = *scaler;
  return h;
}

Status PriorHead::Save(const std::string& path, const std::map<std::string, std::string>& metadata) const {
  std::map<std::string, std::string> meta = metadata;
  meta["config"] = config_.ToJson().dump();
  meta["scaler"] = scaler_.ToJson().dump();
  meta["format"] = "prism-prior-head-v1";
  return SaveParams(path, const_cast<PriorHead*>(this)->Params(), meta);
}

void PriorHead::Forward(const Eigen::Ref<const Eigen::VectorXf>& z, const Eigen::Ref<const Eigen::VectorXf>& z_goal,
                        PriorWorkspace* ws, DiagonalGaussian* out) const {
  const int d = config_.embed_dim, n = config_.output_size();
  ws->input.resize(2 * d);
  ws->input.head(d) = z;
  ws->input.tail(d) = z_goal;
  ws->h0.resize(l0_.out());
  l0_.Forward(ws->input, ws->h0);
  GeluInPlace(ws->h0);
  ws->h1.resize(l1_.out());
  l1_.Forward(ws->h0, ws->h1);
  GeluInPlace(ws->h1);
  ws->out.resize(l2_.out());
  l2_.Forward(ws->h1, ws->out);
  out->mean = ws->out.head(n);
  out->stddev = ws->out.tail(n);
  SoftplusInPlace(out->stddev);
  out->stddev.array() += config_.sigma_min;
}

}  // namespace prism
