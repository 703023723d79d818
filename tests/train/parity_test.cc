// Parity between the libtorch training models and the Eigen inference engine:
// export from libtorch, load with the Eigen engine, run the same inputs.
// Required: max |difference| <= 1e-4 for the encoder, a full-horizon predictor
// rollout and the prior head.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <limits>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "train/prior_trainer.h"
#include "train/sigreg.h"
#include "train/torch_models.h"

namespace prism::train {
namespace {

std::string Temp(const std::string& n) { return (std::filesystem::temp_directory_path() / n).string(); }

WorldModelConfig Config(int action_dim) {
  WorldModelConfig c = *WorldModelConfig::ForTask(action_dim == 2 ? "pusht" : "cube");
  return c;  // the default sizes, so parity covers what ships
}

// Non-trivial BatchNorm statistics, as after training.
void RandomiseBuffers(torch::nn::Module& m) {
  torch::NoGradGuard ng;
  for (auto& b : m.named_buffers(true)) {
    if (b.key().find("running_mean") != std::string::npos) b.value().uniform_(-0.5, 0.5);
    if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 2.0);
  }
  for (auto& p : m.named_parameters(true))
    if (p.key().find("bns") != std::string::npos || p.key().find("norm") != std::string::npos ||
        p.key().find("projector.1") != std::string::npos)
      p.value().add_(torch::randn_like(p.value()) * 0.1);
}

double MaxDiff(const torch::Tensor& t, const float* data) {
  torch::Tensor c = t.detach().contiguous();
  return (c - torch::from_blob(const_cast<float*>(data), c.sizes(), torch::kFloat32)).abs().max().item<double>();
}

// max |z_torch - z_eigen| of one image through both encoders.
double EncoderDiff(TorchWorldModel& twm, const WorldModel& wm, const torch::Tensor& px) {
  const int p = wm.config().image_size;
  torch::Tensor z = twm->Encode(TorchWorldModelImpl::Preprocess(px));
  Image img(p, p);
  std::memcpy(img.rgb.data(), px.data_ptr<uint8_t>(), img.rgb.size());
  EncoderWorkspace ws;
  Eigen::VectorXf ez;
  const Status st = wm.Encode(img, &ws, &ez);
  EXPECT_TRUE(st.ok()) << st.ToString();
  return st.ok() ? MaxDiff(z.view({-1}), ez.data()) : std::numeric_limits<double>::infinity();
}

class Parity : public ::testing::TestWithParam<int> {};

TEST_P(Parity, EncoderRolloutAndPriorMatchWithin1e4) {
  torch::manual_seed(3);
  const WorldModelConfig c = Config(GetParam());
  TorchWorldModel twm(c);
  RandomiseBuffers(*twm);
  twm->eval();
  const std::string path = Temp("prism_parity_wm_" + std::to_string(GetParam()) + ".safetensors");
  ASSERT_TRUE(ExportSafetensors(*twm, path, {{"config", c.ToJson().dump()}}).ok());
  auto wm = WorldModel::Load(path);
  ASSERT_TRUE(wm.ok()) << wm.status().ToString();

  // Encoder on two random images.
  torch::NoGradGuard ng;
  for (int i = 0; i < 2; ++i) {
    torch::Tensor px = torch::randint(0, 256, {1, c.image_size, c.image_size, 3}, torch::kUInt8);
    EXPECT_LE(EncoderDiff(twm, *wm, px), 1e-4) << "encoder, image " << i;
  }

  // Predictor rollout over the full horizon H = 5 for K = 7 candidates.
  const int horizon = 5, k = 7, ba = c.action_block * c.action_dim;
  torch::Tensor history = torch::randn({1, c.history * c.embed_dim});
  torch::Tensor plan = torch::randn({k, horizon * ba});
  torch::Tensor final_t = twm->Rollout(history.expand({k, -1}), plan);  // (K, D)
  Eigen::VectorXf eh = Eigen::Map<Eigen::VectorXf>(history.data_ptr<float>(), history.numel());
  Eigen::MatrixXf cand = Eigen::Map<Eigen::MatrixXf>(plan.data_ptr<float>(), horizon * ba, k);  // row-major (K, HBA) = col-major (HBA, K)
  RolloutWorkspace rws;
  Eigen::MatrixXf final_e;
  wm->Rollout(eh, cand, &rws, &final_e);
  // final_t (K, D) row-major has the memory layout of the column-major (D x K) final_e.
  EXPECT_LE(MaxDiff(final_t, final_e.data()), 1e-4) << "rollout";

  // Prior head.
  PriorHeadConfig pc;
  pc.embed_dim = c.embed_dim;
  pc.action_dim = c.action_dim;
  TorchPriorHead thead(pc);
  const std::string ppath = Temp("prism_parity_prior_" + std::to_string(GetParam()) + ".safetensors");
  ActionScaler scaler = ActionScaler::Identity(c.action_dim);
  ASSERT_TRUE(ExportSafetensors(*thead, ppath, {{"config", pc.ToJson().dump()}, {"scaler", scaler.ToJson().dump()}}).ok());
  auto head = PriorHead::Load(ppath);
  ASSERT_TRUE(head.ok()) << head.status().ToString();
  torch::Tensor z = torch::randn({1, c.embed_dim}), zg = torch::randn({1, c.embed_dim});
  auto [mu, sigma] = thead->forward(z, zg);
  PriorWorkspace pws;
  DiagonalGaussian g;
  head->Forward(Eigen::Map<Eigen::VectorXf>(z.data_ptr<float>(), c.embed_dim),
                Eigen::Map<Eigen::VectorXf>(zg.data_ptr<float>(), c.embed_dim), &pws, &g);
  EXPECT_LE(MaxDiff(mu.view({-1}), g.mean.data()), 1e-4) << "prior mu";
  EXPECT_LE(MaxDiff(sigma.view({-1}), g.stddev.data()), 1e-4) << "prior sigma";
  std::filesystem::remove(path);
  std::filesystem::remove(ppath);
}

INSTANTIATE_TEST_SUITE_P(PushtAndCube, Parity, ::testing::Values(2, 5));

// The keypoint encoder (encoder_pool "spatial_softmax") on a map of 8 x 8 cells, where the softmax's
// cell order and the coordinates' (x, y) order both matter; a flipped grid or transposed map fails here.
TEST(Parity, SpatialSoftmaxEncoderMatchesWithin1e4) {
  torch::manual_seed(5);
  WorldModelConfig c = Config(5);
  c.encoder_channels = {16, 32, 48};
  c.encoder_pool = EncoderPool::kSpatialSoftmax;
  TorchWorldModel twm(c);
  RandomiseBuffers(*twm);
  twm->eval();
  const std::string path = Temp("prism_parity_wm_keypoints.safetensors");
  ASSERT_TRUE(ExportSafetensors(*twm, path, {{"config", c.ToJson().dump()}}).ok());
  auto wm = WorldModel::Load(path);
  ASSERT_TRUE(wm.ok()) << wm.status().ToString();
  EXPECT_EQ(wm->config().encoder_pool, EncoderPool::kSpatialSoftmax);
  EXPECT_EQ(c.EncoderMapSize(), 8);
  torch::NoGradGuard ng;
  for (int i = 0; i < 3; ++i) {
    // A bright square at a different place in each image, so the keypoints differ between them.
    torch::Tensor px = torch::randint(0, 64, {1, c.image_size, c.image_size, 3}, torch::kUInt8);
    px.narrow(1, 8 + 16 * i, 10).narrow(2, 40 - 12 * i, 10).fill_(255);
    EXPECT_LE(EncoderDiff(twm, *wm, px), 1e-4) << "keypoint encoder, image " << i;
  }
  std::filesystem::remove(path);
}

TEST(SigReg, SmallForGaussianLargeForCollapsedEmbeddings) {
  torch::manual_seed(0);
  const double gauss = SigReg(torch::randn({512, 32})).item<double>();
  const double collapsed = SigReg(torch::zeros({512, 32}) + 0.01 * torch::randn({512, 32})).item<double>();
  const double shifted = SigReg(torch::randn({512, 32}) + 2.0).item<double>();
  EXPECT_LT(gauss, 1.0);  // N * statistic: O(1) under the null
  EXPECT_GT(collapsed, 20 * gauss);
  EXPECT_GT(shifted, 20 * gauss);
}

TEST(BetaNll, MatchesHandComputedValue) {
  // One element: a = 1, mu = 0, sigma = 2, beta = 0.5: sg(sigma) * (1/8 + log 2) = 2 * (0.125 + 0.693147)
  torch::Tensor v = BetaNll(torch::zeros({1}), torch::full({1}, 2.0f), torch::ones({1}), 0.5);
  EXPECT_NEAR(v.item<double>(), 2 * (0.125 + std::log(2.0)), 1e-6);
  // beta = 0: plain Gaussian NLL without the constant.
  v = BetaNll(torch::zeros({1}), torch::full({1}, 2.0f), torch::ones({1}), 0.0);
  EXPECT_NEAR(v.item<double>(), 0.125 + std::log(2.0), 1e-6);
  // The stop-gradient: d/dmu with beta = 0.5 is sigma * (mu - a) / sigma^2 = -1/2.
  torch::Tensor mu = torch::zeros({1}, torch::requires_grad());
  BetaNll(mu, torch::full({1}, 2.0f), torch::ones({1}), 0.5).backward();
  EXPECT_NEAR(mu.grad().item<double>(), -0.5, 1e-6);
}

}  // namespace
}  // namespace prism::train
