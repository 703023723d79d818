// The world model and prior head against naive re-implementations built from
// their parameters by name (no GEMM batching, no shared first step).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "common/nn/model_io.h"
#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/util/random.h"

namespace prism {
namespace {

struct Params {
  std::map<std::string, ParamRef> by_name;
  explicit Params(std::vector<ParamRef> p) { for (auto& r : p) by_name.emplace(r.name, r); }
  // y = W x + b in double, W [out, in] row-major.
  Eigen::VectorXd Linear(const std::string& name, const Eigen::VectorXd& x) const {
    const ParamRef& w = by_name.at(name + ".weight");
    const ParamRef& b = by_name.at(name + ".bias");
    Eigen::VectorXd y(w.shape[0]);
    for (int o = 0; o < w.shape[0]; ++o) {
      double acc = b.data[o];
      for (int i = 0; i < w.shape[1]; ++i) acc += double(w.data[o * w.shape[1] + i]) * x[i];
      y[o] = acc;
    }
    return y;
  }
  Eigen::VectorXd LayerNorm(const std::string& name, Eigen::VectorXd x) const {
    const double mean = x.mean();
    x.array() -= mean;
    const double var = x.squaredNorm() / x.size();
    x /= std::sqrt(var + 1e-5);
    for (int i = 0; i < x.size(); ++i) x[i] = x[i] * by_name.at(name + ".weight").data[i] + by_name.at(name + ".bias").data[i];
    return x;
  }
};

Eigen::VectorXd Gelu(Eigen::VectorXd x) {
  for (auto& v : x) v = 0.5 * v * (1 + std::erf(v / std::sqrt(2.0)));
  return x;
}
Eigen::VectorXd Silu(Eigen::VectorXd x) {
  for (auto& v : x) v = v / (1 + std::exp(-v));
  return x;
}

WorldModelConfig SmallConfig() {
  WorldModelConfig c;
  c.image_size = 16;
  c.embed_dim = 8;
  c.encoder_channels = {4, 6};
  c.projector_hidden = 12;
  c.action_dim = 2;
  c.action_block = 3;
  c.action_hidden = 7;
  c.action_embed = 5;
  c.history = 2;
  c.predictor_hidden = 10;
  c.predictor_depth = 2;
  return c;
}

// Perturb norm parameters so LayerNorm/BatchNorm are not identities in the test.
void Perturb(std::vector<ParamRef> params) {
  for (size_t i = 0; i < params.size(); ++i) {
    const ParamRef& p = params[i];
    std::vector<float> u(p.size);
    FillUniform(DeriveKey({99, i}), u.data(), u.size());
    const bool var = p.name.find("running_var") != std::string::npos;
    for (int64_t j = 0; j < p.size; ++j) p.data[j] = var ? 0.5f + u[j] : p.data[j] + 0.2f * (u[j] - 0.5f);
  }
}

TEST(WorldModel, RolloutBackendsAgreeAndBf16StaysClose) {
  const WorldModelConfig c = *WorldModelConfig::ForTask("pusht");
  const WorldModel wm = *WorldModel::Random(c, 4);
  const int d = c.embed_dim, k = 64, horizon = 5;
  Eigen::VectorXf history(c.history * d);
  FillUniform(5, history.data(), history.size());
  Eigen::MatrixXf cand(horizon * c.action_block * c.action_dim, k);
  FillUniform(6, cand.data(), cand.size());
  RolloutWorkspace ws;
  Eigen::MatrixXf z_xsmm, z_eigen, z_bf16;
  wm.Rollout(history, cand, &ws, &z_xsmm);
  SetGemmBackend(GemmBackend::kEigen);
  wm.Rollout(history, cand, &ws, &z_eigen);
  SetGemmBackend(GemmBackend::kXsmm);
  EXPECT_LT((z_xsmm - z_eigen).norm() / z_eigen.norm(), 1e-5f);
  wm.Rollout(history, cand, &ws, &z_bf16, Precision::kBf16);
  EXPECT_EQ(wm.RolloutPrecision(Precision::kBf16), CpuHasBf16() ? Precision::kBf16 : Precision::kFp32);
  EXPECT_EQ(wm.RolloutPrecision(Precision::kFp32), Precision::kFp32);
  const float err = (z_bf16 - z_xsmm).norm() / z_xsmm.norm();
  EXPECT_LT(err, 2e-2f);
  if (CpuHasBf16()) {
    EXPECT_GT(err, 0.0f) << "a bf16 rollout must differ from fp32 somewhere";
  }
}

TEST(WorldModel, BatchedRolloutMatchesANaivePerCandidateRollout) {
  WorldModel wm = *WorldModel::Random(SmallConfig(), 3);
  Perturb(wm.Params());
  // Reload so the cached split of the first layer sees the perturbed weights.
  const std::string path = (std::filesystem::temp_directory_path() / "prism_wm_naive.safetensors").string();
  ASSERT_TRUE(wm.Save(path).ok());
  wm = *WorldModel::Load(path);
  const WorldModelConfig& c = wm.config();
  const int d = c.embed_dim, ba = c.action_block * c.action_dim, horizon = 4, k = 6;
  Eigen::VectorXf history(c.history * d);
  FillUniform(1, history.data(), history.size());
  Eigen::MatrixXf cand(horizon * ba, k);
  FillUniform(2, cand.data(), cand.size());
  cand.array() = cand.array() * 2 - 1;
  RolloutWorkspace ws;
  Eigen::MatrixXf final_z;
  wm.Rollout(history, cand, &ws, &final_z);
  ASSERT_EQ(final_z.rows(), d);
  ASSERT_EQ(final_z.cols(), k);

  Params p(wm.Params());
  for (int j = 0; j < k; ++j) {
    std::vector<Eigen::VectorXd> z;
    for (int h = 0; h < c.history; ++h) z.push_back(history.segment(h * d, d).cast<double>());
    for (int s = 0; s < horizon; ++s) {
      Eigen::VectorXd a = cand.col(j).segment(s * ba, ba).cast<double>();
      Eigen::VectorXd e = p.Linear("action_encoder.2", Silu(p.Linear("action_encoder.0", a)));
      Eigen::VectorXd x(c.history * d + c.action_embed);
      for (int h = 0; h < c.history; ++h) x.segment(h * d, d) = z[z.size() - c.history + h];
      x.tail(c.action_embed) = e;
      for (int l = 0; l < c.predictor_depth; ++l) {
        const std::string b = "predictor.blocks." + std::to_string(l);
        x = Gelu(p.LayerNorm(b + ".norm", p.Linear(b + ".fc", x)));
      }
      z.push_back(z.back() + p.Linear("predictor.out", x));
    }
    for (int i = 0; i < d; ++i) EXPECT_NEAR(final_z(i, j), z.back()[i], 1e-4) << "candidate " << j;
  }
  std::filesystem::remove(path);
}

class EncoderPools : public ::testing::TestWithParam<EncoderPool> {};

TEST_P(EncoderPools, EncoderMatchesANaiveForwardPass) {
  WorldModelConfig config = SmallConfig();
  config.encoder_pool = GetParam();
  WorldModel wm = *WorldModel::Random(config, 4);
  Perturb(wm.Params());
  const WorldModelConfig& c = wm.config();
  Image img(c.image_size, c.image_size);
  for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<uint8_t>(CounterBits(8, i));
  EncoderWorkspace ws;
  Eigen::VectorXf z;
  ASSERT_TRUE(wm.Encode(img, &ws, &z).ok());

  Params p(wm.Params());
  const double mean[3] = {0.485, 0.456, 0.406}, stdv[3] = {0.229, 0.224, 0.225};
  // CHW feature maps as vectors of planes.
  int size = c.image_size, ch = 3;
  std::vector<double> fm(3 * size * size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      for (int k = 0; k < 3; ++k) fm[(k * size + y) * size + x] = (img.pixel(y, x)[k] / 255.0 - mean[k]) / stdv[k];
  for (size_t l = 0; l < c.encoder_channels.size(); ++l) {
    const ParamRef& w = p.by_name.at("encoder.convs." + std::to_string(l) + ".weight");
    const ParamRef& b = p.by_name.at("encoder.convs." + std::to_string(l) + ".bias");
    const std::string bn = "encoder.bns." + std::to_string(l);
    const int out = c.encoder_channels[l], ks = c.encoder_kernel, st = c.encoder_stride, pad = c.encoder_padding;
    const int os = (size + 2 * pad - ks) / st + 1;
    std::vector<double> next(out * os * os);
    for (int o = 0; o < out; ++o)
      for (int oy = 0; oy < os; ++oy)
        for (int ox = 0; ox < os; ++ox) {
          double acc = b.data[o];
          for (int i = 0; i < ch; ++i)
            for (int ky = 0; ky < ks; ++ky)
              for (int kx = 0; kx < ks; ++kx) {
                const int iy = oy * st - pad + ky, ix = ox * st - pad + kx;
                if (iy < 0 || iy >= size || ix < 0 || ix >= size) continue;
                acc += double(w.data[((o * ch + i) * ks + ky) * ks + kx]) * fm[(i * size + iy) * size + ix];
              }
          const double v = (acc - p.by_name.at(bn + ".running_mean").data[o]) /
                               std::sqrt(p.by_name.at(bn + ".running_var").data[o] + 1e-5) *
                               p.by_name.at(bn + ".weight").data[o] + p.by_name.at(bn + ".bias").data[o];
          next[(o * os + oy) * os + ox] = v / (1 + std::exp(-v));  // SiLU
        }
    fm = next;
    size = os;
    ch = out;
  }
  Eigen::VectorXd flat = Eigen::Map<Eigen::VectorXd>(fm.data(), fm.size());
  if (c.encoder_pool == EncoderPool::kSpatialSoftmax) {
    // Per channel: softmax over the size x size cells, then the expected cell centre (x, then y) in [-1, 1].
    flat.resize(2 * ch);
    for (int k = 0; k < ch; ++k) {
      double peak = -1e300, total = 0, ex = 0, ey = 0;
      for (int q = 0; q < size * size; ++q) peak = std::max(peak, fm[k * size * size + q]);
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
          const double e = std::exp(fm[(k * size + y) * size + x] - peak);
          total += e;
          ex += e * (-1 + (2 * x + 1.0) / size);
          ey += e * (-1 + (2 * y + 1.0) / size);
        }
      flat[2 * k] = ex / total;
      flat[2 * k + 1] = ey / total;
    }
  }
  Eigen::VectorXd h = p.Linear("projector.0", p.Linear("encoder.fc", flat));
  for (int i = 0; i < h.size(); ++i)
    h[i] = (h[i] - p.by_name.at("projector.1.running_mean").data[i]) /
               std::sqrt(p.by_name.at("projector.1.running_var").data[i] + 1e-5) *
               p.by_name.at("projector.1.weight").data[i] + p.by_name.at("projector.1.bias").data[i];
  const Eigen::VectorXd expected = p.Linear("projector.3", Gelu(h));
  ASSERT_EQ(z.size(), expected.size());
  for (int i = 0; i < z.size(); ++i) EXPECT_NEAR(z[i], expected[i], 1e-4);

  Image wrong(c.image_size + 1, c.image_size);
  EXPECT_FALSE(wm.Encode(wrong, &ws, &z).ok());
}

INSTANTIATE_TEST_SUITE_P(FlattenAndKeypoints, EncoderPools,
                         ::testing::Values(EncoderPool::kFlatten, EncoderPool::kSpatialSoftmax),
                         [](const auto& info) { return std::string(EncoderPoolName(info.param)); });

TEST(WorldModel, EncoderPoolInTheConfigJson) {
  WorldModelConfig c = SmallConfig();
  EXPECT_FALSE(c.ToJson().contains("encoder_pool"));  // the default is not written: older files re-save as they were
  EXPECT_EQ(c.EncoderFeatureWidth(), 6 * 4 * 4);
  c.encoder_pool = EncoderPool::kSpatialSoftmax;
  EXPECT_EQ(c.EncoderFeatureWidth(), 2 * 6);
  auto back = WorldModelConfig::FromJson(c.ToJson());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->encoder_pool, EncoderPool::kSpatialSoftmax);
  nlohmann::json bad = c.ToJson();
  bad["encoder_pool"] = "maxpool";
  auto err = WorldModelConfig::FromJson(bad);
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.status().ToString().find("encoder_pool 'maxpool'"), std::string::npos) << err.status().ToString();
}

TEST(WorldModel, SaveLoadRoundTripIsExact) {
  WorldModel wm = *WorldModel::Random(SmallConfig(), 5);
  const std::string path = (std::filesystem::temp_directory_path() / "prism_wm_rt.safetensors").string();
  ASSERT_TRUE(wm.Save(path, {{"provenance", "{\"seed\": 5}"}}).ok());
  auto back = WorldModel::Load(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->config().ToJson(), wm.config().ToJson());
  Eigen::MatrixXf cand = Eigen::MatrixXf::Constant(2 * 6, 3, 0.3f), z1, z2;
  Eigen::VectorXf hist = Eigen::VectorXf::Ones(16);
  RolloutWorkspace ws;
  wm.Rollout(hist, cand, &ws, &z1);
  back->Rollout(hist, cand, &ws, &z2);
  EXPECT_EQ(z1, z2);
  std::filesystem::remove(path);
}

TEST(WorldModel, MismatchedFilesNameTheProblem) {
  const auto dir = std::filesystem::temp_directory_path();
  WorldModel wm = *WorldModel::Random(SmallConfig(), 5);
  std::vector<ParamRef> params = wm.Params();
  std::map<std::string, std::string> meta = {{"config", wm.config().ToJson().dump()}};

  // A missing tensor.
  std::vector<ParamRef> fewer(params.begin(), params.end() - 1);
  ASSERT_TRUE(SaveParams((dir / "prism_wm_missing.safetensors").string(), fewer, meta).ok());
  auto r = WorldModel::Load((dir / "prism_wm_missing.safetensors").string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("missing tensor '" + params.back().name + "'"), std::string::npos)
      << r.status().message();

  // A config that disagrees with the weights: the shape error names the tensor.
  WorldModelConfig bigger = wm.config();
  bigger.predictor_hidden = 11;
  meta["config"] = bigger.ToJson().dump();
  ASSERT_TRUE(SaveParams((dir / "prism_wm_shape.safetensors").string(), params, meta).ok());
  r = WorldModel::Load((dir / "prism_wm_shape.safetensors").string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("predictor.blocks.0.fc.weight"), std::string::npos) << r.status().message();

  // No config at all, and an unknown config field.
  ASSERT_TRUE(SaveParams((dir / "prism_wm_noconfig.safetensors").string(), params, {}).ok());
  r = WorldModel::Load((dir / "prism_wm_noconfig.safetensors").string());
  EXPECT_NE(r.status().message().find("'config'"), std::string::npos);
  nlohmann::json cj = wm.config().ToJson();
  cj["predictor_heads"] = 4;
  meta["config"] = cj.dump();
  ASSERT_TRUE(SaveParams((dir / "prism_wm_field.safetensors").string(), params, meta).ok());
  r = WorldModel::Load((dir / "prism_wm_field.safetensors").string());
  EXPECT_NE(r.status().message().find("predictor_heads"), std::string::npos);

  // An extra tensor.
  float extra = 1;
  std::vector<TensorToWrite> t;
  for (const ParamRef& p : params) t.push_back({p.name, p.shape, p.data});
  t.push_back({"predictor.extra", {1}, &extra});
  meta["config"] = wm.config().ToJson().dump();
  ASSERT_TRUE(WriteSafetensors((dir / "prism_wm_extra.safetensors").string(), t, meta).ok());
  r = WorldModel::Load((dir / "prism_wm_extra.safetensors").string());
  EXPECT_NE(r.status().message().find("unexpected tensor 'predictor.extra'"), std::string::npos);
  for (const char* f : {"missing", "shape", "noconfig", "field", "extra"})
    std::filesystem::remove(dir / (std::string("prism_wm_") + f + ".safetensors"));
}

TEST(PriorHead, MatchesTheDefinitionAndRespectsTheSigmaFloor) {
  PriorHeadConfig c;
  c.embed_dim = 6;
  c.horizon = 2;
  c.action_block = 3;
  c.action_dim = 2;
  c.hidden = 16;
  PriorHead head = *PriorHead::Random(c, 7);
  Eigen::VectorXf z(6), g(6);
  FillUniform(1, z.data(), 6);
  FillUniform(2, g.data(), 6);
  PriorWorkspace ws;
  DiagonalGaussian out;
  head.Forward(z, g, &ws, &out);
  ASSERT_EQ(out.mean.size(), 12);
  Params p(head.Params());
  Eigen::VectorXd x(12);
  x << z.cast<double>(), g.cast<double>();
  const Eigen::VectorXd y = p.Linear("net.4", Gelu(p.Linear("net.2", Gelu(p.Linear("net.0", x)))));
  for (int i = 0; i < 12; ++i) {
    EXPECT_NEAR(out.mean[i], y[i], 1e-5);
    EXPECT_NEAR(out.stddev[i], std::log1p(std::exp(y[12 + i])) + 0.05, 1e-5);
    EXPECT_GT(out.stddev[i], 0.05f);
  }
  EXPECT_EQ(head.num_params(), (12 * 16 + 16) + (16 * 16 + 16) + (16 * 24 + 24));
}

TEST(PriorHead, SaveLoadKeepsTheScaler) {
  PriorHeadConfig c;
  c.embed_dim = 4;
  c.hidden = 8;
  PriorHead head = *PriorHead::Random(c, 1);
  head.set_scaler(ActionScaler(Eigen::Vector2f(1, 2), Eigen::Vector2f(3, 4)));
  const std::string path = (std::filesystem::temp_directory_path() / "prism_prior_rt.safetensors").string();
  ASSERT_TRUE(head.Save(path).ok());
  auto back = PriorHead::Load(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->scaler().scale(), head.scaler().scale());
  EXPECT_EQ(back->config().ToJson(), head.config().ToJson());
  // A world-model file is not a prior file.
  WorldModel wm = *WorldModel::Random(SmallConfig(), 1);
  ASSERT_TRUE(wm.Save(path).ok());
  EXPECT_FALSE(PriorHead::Load(path).ok());
  std::filesystem::remove(path);
}

TEST(WorldModel, DefaultSizesPerTask) {
  auto p = WorldModelConfig::ForTask("pusht");
  auto c = WorldModelConfig::ForTask("cube");
  ASSERT_TRUE(p.ok() && c.ok());
  EXPECT_EQ(p->action_dim, 2);
  EXPECT_EQ(c->action_dim, 5);
  EXPECT_FALSE(WorldModelConfig::ForTask("cartpole").ok());
  WorldModelConfig tiny = *p;
  tiny.image_size = 8;  // four stride-2 convs shrink 8 px below 1
  tiny.encoder_channels = {4, 4, 4, 4, 4};
  EXPECT_FALSE(tiny.Validate().ok());
}

}  // namespace
}  // namespace prism
