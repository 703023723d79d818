// ImportSafetensors (the inverse of ExportSafetensors) and RecalibrateBatchNorm.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>

#include "train/torch_models.h"

namespace prism::train {
namespace {

std::string Temp(const std::string& n) { return (std::filesystem::temp_directory_path() / n).string(); }

TEST(ImportSafetensors, RestoresEveryParameterAndBufferExactly) {
  torch::manual_seed(5);
  const WorldModelConfig c = *WorldModelConfig::ForTask("cube");
  TorchWorldModel a(c);
  {
    torch::NoGradGuard ng;
    for (auto& b : a->named_buffers(true))
      if (b.key().find("running_") != std::string::npos) b.value().uniform_(0.5, 2.0);
  }
  const std::string path = Temp("prism_import_wm.safetensors");
  ASSERT_TRUE(ExportSafetensors(*a, path, {{"config", c.ToJson().dump()}}).ok());
  torch::manual_seed(6);
  TorchWorldModel b(c);  // other random weights
  auto file = SafetensorsFile::Load(path);
  ASSERT_TRUE(file.ok()) << file.status().ToString();
  ASSERT_TRUE(ImportSafetensors(*b, *file).ok());
  auto pb = b->named_parameters(true);
  for (const auto& p : a->named_parameters(true)) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  auto bb = b->named_buffers(true);
  for (const auto& x : a->named_buffers(true)) {
    if (x.key().find("num_batches_tracked") != std::string::npos) continue;
    EXPECT_TRUE(torch::equal(x.value(), bb[x.key()])) << x.key();
  }

  // A model of another size: the first mismatching tensor is named.
  WorldModelConfig wider = c;
  wider.predictor_hidden = 224;
  TorchWorldModel w(wider);
  Status s = ImportSafetensors(*w, *file);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("predictor"), std::string::npos) << s.message();
  std::filesystem::remove(path);
}

TEST(RecalibrateBatchNorm, RunningStatsBecomeThePlainAverageOfTheBatches) {
  torch::nn::Sequential net(torch::nn::BatchNorm1d(2));
  auto* bn = net[0]->as<torch::nn::BatchNorm1d>();
  {
    torch::NoGradGuard ng;
    bn->running_mean.fill_(100);  // stale statistics that must be forgotten
    bn->running_var.fill_(100);
  }
  // Three batches of 4 rows (batch means and unbiased variances checked below).
  std::vector<torch::Tensor> batches = {
      torch::tensor({{1.f, 0.f}, {1.f, 2.f}, {1.f, 0.f}, {1.f, 2.f}}),
      torch::tensor({{1.f, 1.f}, {3.f, 1.f}, {1.f, 1.f}, {3.f, 1.f}}),
      torch::tensor({{6.f, 4.f}, {6.f, 0.f}, {6.f, 4.f}, {6.f, 0.f}})};
  RecalibrateBatchNorm(*net, 3, [&](int i) { net->forward(batches[i]); });
  EXPECT_FALSE(net->is_training());
  ASSERT_TRUE(bn->options.momentum().has_value());
  EXPECT_DOUBLE_EQ(*bn->options.momentum(), 0.1);  // restored
  // Means: col 0 (1 + 2 + 6) / 3 = 3; col 1 (1 + 1 + 2) / 3 = 4/3.
  EXPECT_NEAR(bn->running_mean[0].item<float>(), 3.0f, 1e-6);
  EXPECT_NEAR(bn->running_mean[1].item<float>(), 4.0f / 3, 1e-6);
  // Unbiased variances per batch: col 0: 0, 4/3, 0 -> 4/9; col 1: 4/3, 0, 16/3 -> 20/9.
  EXPECT_NEAR(bn->running_var[0].item<float>(), 4.0f / 9, 1e-6);
  EXPECT_NEAR(bn->running_var[1].item<float>(), 20.0f / 9, 1e-6);
}

}  // namespace
}  // namespace prism::train
