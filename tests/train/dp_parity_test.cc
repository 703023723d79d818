// Parity between the libtorch Diffusion Policy (train/torch_unet1d.h, train/dp_trainer.h) and the Eigen
// engine (common/nn/conditional_unet1d.h, ddim_sampler.h, diffusion_policy.h): export from libtorch, load
// with DiffusionPolicy::Load, run the same inputs. Required (issue 13): max |difference| <= 1e-4 on one
// denoising step and on a full seeded 10-step DDIM sample, at the default (shipped) sizes.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "common/nn/ddim_sampler.h"
#include "common/nn/diffusion_policy.h"
#include "common/util/random.h"
#include "train/dp_trainer.h"
#include "train/torch_models.h"
#include "train/torch_unet1d.h"

namespace prism::train {
namespace {

std::string Temp(const std::string& n) { return (std::filesystem::temp_directory_path() / n).string(); }

// An Eigen (A x T) map <-> a torch (1, A, T) tensor.
torch::Tensor ToTorch(const Eigen::MatrixXf& m) {
  return torch::from_blob(const_cast<float*>(m.data()), {m.cols(), m.rows()}, torch::kFloat32).t().unsqueeze(0).clone();
}
Eigen::MatrixXf ToEigen(const torch::Tensor& t) {  // (1, A, T)
  torch::Tensor c = t.squeeze(0).t().contiguous();  // (T, A): the memory of a column-major (A x T)
  Eigen::MatrixXf m(c.size(1), c.size(0));
  std::memcpy(m.data(), c.data_ptr<float>(), sizeof(float) * m.size());
  return m;
}

struct Exported {
  DiffusionPolicyConfig config;
  TorchConditionalUnet1D torch_model{nullptr};
  std::string path;
};

Exported Export(int action_dim, const std::string& name) {
  torch::manual_seed(11 + action_dim);
  Exported e;
  e.config.embed_dim = 64;
  e.config.unet.action_dim = action_dim;
  e.config.unet.cond_dim = 128;  // the shipped defaults otherwise
  e.torch_model = TorchConditionalUnet1D(e.config.unet);
  {
    torch::NoGradGuard ng;  // non-trivial GroupNorm affine parameters, as after training
    for (auto& p : e.torch_model->named_parameters())
      if (p.key().find("block.1.") != std::string::npos) p.value().add_(torch::randn_like(p.value()) * 0.2);
  }
  e.torch_model->eval();
  ActionRange r;
  r.min = Eigen::VectorXf::Constant(action_dim, -2.0f);
  r.max = Eigen::VectorXf::LinSpaced(action_dim, 1.0f, 3.0f);
  e.path = Temp(name);
  EXPECT_TRUE(ExportSafetensors(*e.torch_model, e.path,
                                {{"format", "prism-dp-v1"}, {"config", e.config.ToJson().dump()},
                                 {"normalizer", r.ToJson().dump()}, {"world_model", "abc"}})
                  .ok());
  return e;
}

class DpParity : public ::testing::TestWithParam<int> {};

TEST_P(DpParity, OneDenoisingStepAndATenStepDdimSampleMatchWithin1e4) {
  Exported e = Export(GetParam(), "prism_dp_parity_" + std::to_string(GetParam()) + ".safetensors");
  auto dp = DiffusionPolicy::Load(e.path);
  ASSERT_TRUE(dp.ok()) << dp.status().ToString();
  EXPECT_EQ(dp->world_model_digest(), "abc");
  int64_t torch_params = 0;
  for (const auto& p : e.torch_model->parameters()) torch_params += p.numel();
  EXPECT_EQ(dp->num_params(), torch_params);
  const int a = GetParam(), t = e.config.unet.horizon;

  torch::NoGradGuard ng;
  const Eigen::MatrixXf x = Eigen::MatrixXf::Random(a, t);
  const Eigen::VectorXf cond = Eigen::VectorXf::Random(128) * 2.0f;
  torch::Tensor tc = torch::from_blob(const_cast<float*>(cond.data()), {1, 128}, torch::kFloat32).clone();
  for (float step : {0.0f, 37.0f, 99.0f}) {
    Eigen::MatrixXf eps;
    ASSERT_TRUE(dp->unet().Forward(x, step, cond, &eps).ok());
    torch::Tensor te = e.torch_model->forward(ToTorch(x), torch::full({1}, step), tc);
    EXPECT_LE((ToEigen(te) - eps).cwiseAbs().maxCoeff(), 1e-4f) << "step " << step;
    EXPECT_GT(eps.cwiseAbs().maxCoeff(), 1e-3f);  // not a trivially zero output
  }

  // A full sample: the Eigen sampler's own start noise, given to the libtorch sampler.
  const uint64_t key = 12345;
  Eigen::MatrixXf chunk, start(a, t);
  ASSERT_TRUE(DdimSample(dp->unet(), cond, 100, 10, key, &chunk).ok());
  NormalScratch scratch;
  FillStandardNormal(DeriveKey({key, 0xD1FF}), start.data(), static_cast<size_t>(start.size()), &scratch);
  torch::Tensor ts = DdimSampleTorch(e.torch_model, tc, ToTorch(start), 100, 10);
  EXPECT_LE((ToEigen(ts) - chunk).cwiseAbs().maxCoeff(), 1e-4f);
  EXPECT_LE(chunk.cwiseAbs().maxCoeff(), 1.0f + 1e-6f);

  // Act de-normalises the first `execute` steps of that sample.
  Eigen::MatrixXf act;
  ASSERT_TRUE(dp->Act(cond.head(64), cond.tail(64), key, &act).ok());
  ASSERT_EQ(act.rows(), a);
  ASSERT_EQ(act.cols(), e.config.execute);
  for (int j = 0; j < e.config.execute; ++j)
    for (int i = 0; i < a; ++i) EXPECT_NEAR(act(i, j), dp->range().Denormalise(i, chunk(i, j)), 1e-6f);
}

INSTANTIATE_TEST_SUITE_P(PushTAndCube, DpParity, ::testing::Values(2, 5));

TEST(DpFile, BadOrMismatchedFilesGiveNamedErrors) {
  Exported e = Export(2, "prism_dp_bad_base.safetensors");
  // Not a dp file at all (a world-model-like format tag).
  const std::string other = Temp("prism_dp_bad_format.safetensors");
  ASSERT_TRUE(ExportSafetensors(*e.torch_model, other, {{"format", "prism-prior-head-v1"}, {"config", e.config.ToJson().dump()}}).ok());
  auto r = DiffusionPolicy::Load(other);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("prism-dp-v1"), std::string::npos) << r.status().ToString();
  // A config whose sizes disagree with the tensors.
  DiffusionPolicyConfig wrong = e.config;
  wrong.unet.down_dims = {16, 32, 64};
  const std::string sizes = Temp("prism_dp_bad_sizes.safetensors");
  ActionRange range{Eigen::VectorXf::Zero(2), Eigen::VectorXf::Ones(2)};
  ASSERT_TRUE(ExportSafetensors(*e.torch_model, sizes, {{"format", "prism-dp-v1"}, {"config", wrong.ToJson().dump()},
                                                      {"normalizer", range.ToJson().dump()}}).ok());
  r = DiffusionPolicy::Load(sizes);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("prism_dp_bad_sizes"), std::string::npos) << r.status().ToString();
  // cond_dim that is not 2 * embed_dim, and a normaliser of the wrong width.
  nlohmann::json cj = e.config.ToJson();
  cj["embed_dim"] = 32;
  auto c = DiffusionPolicyConfig::FromJson(cj);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("cond_dim"), std::string::npos);
  ActionRange three{Eigen::VectorXf::Zero(3), Eigen::VectorXf::Ones(3)};
  auto p = DiffusionPolicy::Random(e.config, three, 0);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("action range"), std::string::npos);
}

}  // namespace
}  // namespace prism::train
