// CheckpointDir (train/checkpoint.h): round trip, generations as the commit point, legacy folders, named errors.
#include "train/checkpoint.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace prism::train {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("prism_checkpoint_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

float FirstWeight(torch::nn::Linear& m) { return m->weight.view(-1)[0].item<float>(); }
void SetFirstWeight(torch::nn::Linear& m, float v) {
  torch::NoGradGuard ng;
  m->weight.view(-1)[0] = v;
}

TEST(CheckpointDir, RoundTripsModulesAndState) {
  const fs::path d = TempDir("round");
  torch::nn::Linear a(3, 2), b(3, 2);
  SetFirstWeight(a, 1.5f);
  CheckpointDir ck("train-test", (d / "x.ckpt").string());
  EXPECT_FALSE(ck.HasState());
  ASSERT_TRUE(ck.Save({CheckpointDir::Of("model", a)}, {{"step", 7}}).ok());
  ASSERT_TRUE(ck.HasState());
  auto st = ck.ReadState();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ((*st)["step"], 7);
  EXPECT_EQ((*st)["checkpoint_generation"], 1);
  ASSERT_TRUE(ck.Load(*st, {CheckpointDir::Of("model", b)}).ok());
  EXPECT_EQ(FirstWeight(b), 1.5f);
  fs::remove_all(d);
}

TEST(CheckpointDir, StateJsonIsTheCommitPointAndOldGenerationsGo) {
  const fs::path d = TempDir("gen");
  const std::string dir = (d / "x.ckpt").string();
  torch::nn::Linear a(3, 2), b(3, 2);
  CheckpointDir ck("train-test", dir);
  SetFirstWeight(a, 1.0f);
  ASSERT_TRUE(ck.Save({CheckpointDir::Of("model", a)}, {{"step", 1}}).ok());
  SetFirstWeight(a, 2.0f);
  ASSERT_TRUE(ck.Save({CheckpointDir::Of("model", a)}, {{"step", 2}}).ok());
  EXPECT_TRUE(fs::exists(dir + "/model.2.pt"));
  EXPECT_FALSE(fs::exists(dir + "/model.1.pt"));
  // A crash after the next generation's files but before its state.json: the folder still reads as generation 2.
  SetFirstWeight(a, 3.0f);
  torch::save(a, dir + "/model.3.pt");
  auto st = ck.ReadState();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ((*st)["step"], 2);
  ASSERT_TRUE(ck.Load(*st, {CheckpointDir::Of("model", b)}).ok());
  EXPECT_EQ(FirstWeight(b), 2.0f);
  fs::remove_all(d);
}

TEST(CheckpointDir, ANewObjectOnTheFolderContinuesItsGeneration) {
  const fs::path d = TempDir("resume");
  const std::string dir = (d / "x.ckpt").string();
  torch::nn::Linear a(3, 2), b(3, 2);
  {
    CheckpointDir first("train-test", dir);
    ASSERT_TRUE(first.Save({CheckpointDir::Of("model", a)}, {{"step", 1}}).ok());
    ASSERT_TRUE(first.Save({CheckpointDir::Of("model", a)}, {{"step", 2}}).ok());
  }
  CheckpointDir resumed("train-test", dir);  // a later process (--resume)
  SetFirstWeight(a, 5.0f);
  ASSERT_TRUE(resumed.Save({CheckpointDir::Of("model", a)}, {{"step", 3}}).ok());
  EXPECT_TRUE(fs::exists(dir + "/model.3.pt"));
  EXPECT_FALSE(fs::exists(dir + "/model.2.pt"));
  auto st = resumed.ReadState();
  ASSERT_TRUE(st.ok());
  EXPECT_EQ((*st)["checkpoint_generation"], 3);
  ASSERT_TRUE(resumed.Load(*st, {CheckpointDir::Of("model", b)}).ok());
  EXPECT_EQ(FirstWeight(b), 5.0f);
  fs::remove_all(d);
}

TEST(CheckpointDir, ReadsFoldersFromBeforeGenerations) {
  const fs::path d = TempDir("legacy");
  const std::string dir = (d / "x.ckpt").string();
  fs::create_directories(dir);
  torch::nn::Linear a(3, 2), b(3, 2);
  SetFirstWeight(a, 4.0f);
  torch::save(a, dir + "/model.pt");
  std::ofstream(dir + "/state.json") << R"({"step": 5})";
  CheckpointDir ck("train-test", dir);
  auto st = ck.ReadState();
  ASSERT_TRUE(st.ok());
  ASSERT_TRUE(ck.Load(*st, {CheckpointDir::Of("model", b)}).ok());
  EXPECT_EQ(FirstWeight(b), 4.0f);
  // The next save moves the folder onto generations and removes the legacy file.
  ASSERT_TRUE(ck.Save({CheckpointDir::Of("model", a)}, *st).ok());
  EXPECT_TRUE(fs::exists(dir + "/model.1.pt"));
  EXPECT_FALSE(fs::exists(dir + "/model.pt"));
  fs::remove_all(d);
}

TEST(CheckpointDir, AMissingFileIsANamedError) {
  const fs::path d = TempDir("missing");
  const std::string dir = (d / "x.ckpt").string();
  torch::nn::Linear a(3, 2);
  CheckpointDir ck("train-test", dir);
  ASSERT_TRUE(ck.Save({CheckpointDir::Of("model", a)}, {{"step", 1}}).ok());
  fs::remove(dir + "/model.1.pt");
  auto st = ck.ReadState();
  ASSERT_TRUE(st.ok());
  const Status s = ck.Load(*st, {CheckpointDir::Of("model", a)});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("train-test: cannot read the checkpoint '" + dir + "'"), std::string::npos) << s.message();
  fs::remove_all(d);
}

}  // namespace
}  // namespace prism::train
