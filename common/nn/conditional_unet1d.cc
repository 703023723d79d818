#include "common/nn/conditional_unet1d.h"

#include "common/contract/field_reader.h"

namespace prism {

Status ConditionalUnet1DConfig::Validate() const {
  auto bad = [](const std::string& what) { return InvalidArgument("unet1d config: " + what); };
  if (action_dim < 1 || horizon < 1 || cond_dim < 1 || step_embed < 4 || step_embed % 2 != 0)
    return bad("action_dim, horizon, cond_dim must be >= 1 and step_embed even and >= 4");
  if (down_dims.empty()) return bad("down_dims must not be empty");
  if (kernel < 1 || kernel % 2 == 0) return bad("kernel must be odd, got " + std::to_string(kernel));
  if (groups < 1) return bad("groups must be >= 1");
  for (int d : down_dims)
    if (d < 1 || d % groups != 0)
      return bad("every down_dim must be a positive multiple of groups (" + std::to_string(groups) + "), got " +
                 std::to_string(d));
  const int factor = 1 << (down_dims.size() - 1);
  if (horizon % factor != 0)
    return bad("horizon " + std::to_string(horizon) + " must be divisible by 2^(levels - 1) = " + std::to_string(factor));
  return Status::Ok();
}

nlohmann::json ConditionalUnet1DConfig::ToJson() const {
  return {{"action_dim", action_dim}, {"horizon", horizon}, {"cond_dim", cond_dim}, {"step_embed", step_embed},
          {"down_dims", down_dims},   {"kernel", kernel},   {"groups", groups}};
}

StatusOr<ConditionalUnet1DConfig> ConditionalUnet1DConfig::FromJson(const nlohmann::json& j) {
  contract::FieldReader r(j, "unet1d config");
  ConditionalUnet1DConfig c;
  c.action_dim = static_cast<int>(r.Int("action_dim", 1, 64));
  c.horizon = static_cast<int>(r.Int("horizon", 1, 4096));
  c.cond_dim = static_cast<int>(r.Int("cond_dim", 1, 65536));
  c.step_embed = static_cast<int>(r.Int("step_embed", 4, 65536));
  c.kernel = static_cast<int>(r.Int("kernel", 1, 63));
  c.groups = static_cast<int>(r.Int("groups", 1, 4096));
  PRISM_RETURN_IF_ERROR(r.status());
  const nlohmann::json* dims = r.Member("down_dims");
  if (dims == nullptr || !dims->is_array() || dims->empty() || dims->size() > 8)
    return InvalidArgument("unet1d config.down_dims must be an array of 1 to 8 integers");
  c.down_dims.clear();
  for (const auto& d : *dims) {
    if (!d.is_number_integer() || d.get<int64_t>() < 1 || d.get<int64_t>() > 65536)
      return InvalidArgument("unet1d config.down_dims must hold integers in [1, 65536], got " + contract::DescribeJson(d));
    c.down_dims.push_back(static_cast<int>(d.get<int64_t>()));
  }
  PRISM_RETURN_IF_ERROR(c.Validate());
  return c;
}

void ConditionalUnet1D::Conv1dBlock::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf* cols,
                                             Eigen::MatrixXf* y) const {
  conv.Forward(x, cols, y);
  norm.ForwardInPlace(*y);
  MishInPlace(*y);
}

void ConditionalUnet1D::ResBlock::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, const Eigen::VectorXf& mish_g,
                                          Eigen::MatrixXf* y) const {
  Eigen::MatrixXf cols, h;
  block0.Forward(x, &cols, &h);
  Eigen::VectorXf film(cond_encoder.out());
  cond_encoder.Forward(mish_g, film);
  const Eigen::Index c = h.rows();
  FilmInPlace(film.head(c), film.tail(c), h);
  block1.Forward(h, &cols, y);
  if (has_residual_conv) {
    Eigen::MatrixXf r;
    residual_conv.Forward(x, &cols, &r);
    *y += r;
  } else {
    *y += x;
  }
}

void ConditionalUnet1D::ResBlock::Params(const std::string& p, std::vector<ParamRef>* out) {
  block0.conv.Params(p + ".blocks.0.block.0", out);
  block0.norm.Params(p + ".blocks.0.block.1", out);
  block1.conv.Params(p + ".blocks.1.block.0", out);
  block1.norm.Params(p + ".blocks.1.block.1", out);
  cond_encoder.Params(p + ".cond_encoder.1", out);
  if (has_residual_conv) residual_conv.Params(p + ".residual_conv", out);
}

ConditionalUnet1D::ResBlock ConditionalUnet1D::MakeRes(int in, int out, int cond, int k, int groups) {
  ConditionalUnet1D::ResBlock r;
  r.block0 = {Conv1d(in, out, k, 1, k / 2), GroupNorm(groups, out)};
  r.block1 = {Conv1d(out, out, k, 1, k / 2), GroupNorm(groups, out)};
  r.cond_encoder = Linear(cond, 2 * out);
  r.has_residual_conv = in != out;
  if (r.has_residual_conv) r.residual_conv = Conv1d(in, out, 1);
  return r;
}

ConditionalUnet1D::ConditionalUnet1D(const ConditionalUnet1DConfig& c) : config_(c) {
  const int e = c.step_embed, g = e + c.cond_dim, k = c.kernel, n = static_cast<int>(c.down_dims.size());
  step_fc0_ = Linear(e, 4 * e);
  step_fc1_ = Linear(4 * e, e);
  std::vector<std::pair<int, int>> in_out;
  for (int i = 0; i < n; ++i) in_out.push_back({i == 0 ? c.action_dim : c.down_dims[i - 1], c.down_dims[i]});
  for (int i = 0; i < n; ++i) {
    const auto [din, dout] = in_out[i];
    Level l;
    l.res0 = MakeRes(din, dout, g, k, c.groups);
    l.res1 = MakeRes(dout, dout, g, k, c.groups);
    l.has_resample = i < n - 1;
    if (l.has_resample) l.down = Conv1d(dout, dout, 3, 2, 1);
    down_.push_back(std::move(l));
  }
  const int last = c.down_dims.back();
  mid0_ = MakeRes(last, last, g, k, c.groups);
  mid1_ = MakeRes(last, last, g, k, c.groups);
  for (int i = n - 1; i >= 1; --i) {  // reversed(in_out[1:])
    const auto [din, dout] = in_out[i];
    Level l;
    l.res0 = MakeRes(2 * dout, din, g, k, c.groups);
    l.res1 = MakeRes(din, din, g, k, c.groups);
    l.has_resample = true;  // DP's is_last test (ind >= len(in_out) - 1) never holds over in_out[1:]
    l.up = ConvTranspose1d(din, din, 4, 2, 1);
    up_.push_back(std::move(l));
  }
  final_block_ = {Conv1d(c.down_dims[0], c.down_dims[0], k, 1, k / 2), GroupNorm(c.groups, c.down_dims[0])};
  final_conv_ = Conv1d(c.down_dims[0], c.action_dim, 1);
}

StatusOr<ConditionalUnet1D> ConditionalUnet1D::Random(const ConditionalUnet1DConfig& config, uint64_t seed) {
  PRISM_RETURN_IF_ERROR(config.Validate());
  ConditionalUnet1D m(config);
  RandomInitParams(m.Params(), seed);
  return m;
}

std::vector<ParamRef> ConditionalUnet1D::Params() {
  std::vector<ParamRef> out;
  step_fc0_.Params("diffusion_step_encoder.1", &out);
  step_fc1_.Params("diffusion_step_encoder.3", &out);
  for (size_t i = 0; i < down_.size(); ++i) {
    const std::string p = "down_modules." + std::to_string(i);
    down_[i].res0.Params(p + ".0", &out);
    down_[i].res1.Params(p + ".1", &out);
    if (down_[i].has_resample) down_[i].down.Params(p + ".2.conv", &out);
  }
  mid0_.Params("mid_modules.0", &out);
  mid1_.Params("mid_modules.1", &out);
  for (size_t i = 0; i < up_.size(); ++i) {
    const std::string p = "up_modules." + std::to_string(i);
    up_[i].res0.Params(p + ".0", &out);
    up_[i].res1.Params(p + ".1", &out);
    if (up_[i].has_resample) up_[i].up.Params(p + ".2.conv", &out);
  }
  final_block_.conv.Params("final_conv.0.block.0", &out);
  final_block_.norm.Params("final_conv.0.block.1", &out);
  final_conv_.Params("final_conv.1", &out);
  return out;
}

int64_t ConditionalUnet1D::num_params() const {
  int64_t n = 0;
  for (const ParamRef& p : const_cast<ConditionalUnet1D*>(this)->Params()) n += p.size;
  return n;
}

Status ConditionalUnet1D::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x, float step,
                                  const Eigen::Ref<const Eigen::VectorXf>& cond, Eigen::MatrixXf* eps) const {
  const ConditionalUnet1DConfig& c = config_;
  if (x.rows() != c.action_dim || x.cols() != c.horizon || cond.size() != c.cond_dim)
    return InvalidArgument("unet1d forward: x must be " + std::to_string(c.action_dim) + " x " + std::to_string(c.horizon) +
                           " and cond " + std::to_string(c.cond_dim) + " values, got " + std::to_string(x.rows()) + " x " +
                           std::to_string(x.cols()) + " and " + std::to_string(cond.size()));
  Eigen::VectorXf emb, s0(step_fc0_.out()), s(step_fc1_.out());
  SinusoidalEmbedding(step, c.step_embed, &emb);
  step_fc0_.Forward(emb, s0);
  MishInPlace(s0);
  step_fc1_.Forward(s0, s);
  Eigen::VectorXf g(s.size() + cond.size());
  g << s, cond;
  MishInPlace(g);  // every cond_encoder starts with Mish: apply it once

  Eigen::MatrixXf h = x, tmp, cols;
  std::vector<Eigen::MatrixXf> skips;
  for (const Level& l : down_) {
    l.res0.Forward(h, g, &tmp);
    l.res1.Forward(tmp, g, &h);
    skips.push_back(h);
    if (l.has_resample) {
      l.down.Forward(h, &cols, &tmp);
      h = tmp;
    }
  }
  mid0_.Forward(h, g, &tmp);
  mid1_.Forward(tmp, g, &h);
  for (const Level& l : up_) {
    const Eigen::MatrixXf& skip = skips.back();
    Eigen::MatrixXf cat(h.rows() + skip.rows(), h.cols());
    cat << h, skip;
    skips.pop_back();
    l.res0.Forward(cat, g, &tmp);
    l.res1.Forward(tmp, g, &h);
    if (l.has_resample) {
      l.up.Forward(h, &cols, &tmp);
      h = tmp;
    }
  }
  final_block_.Forward(h, &cols, &tmp);
  final_conv_.Forward(tmp, &cols, eps);
  return Status::Ok();
}

}  // namespace prism
