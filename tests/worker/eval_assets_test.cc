// The worker's assets: which set a job's start/goal pairs come from (the evaluation set under
// the heldout protocol, the training set under the reference protocol), made from the flags when
// missing and refused when an existing file does not match them.
#include "worker/eval_assets.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "common/contract/job_spec.h"
#include "common/dataset/collect.h"
#include "worker/job_runner.h"

namespace prism::worker {
namespace {

using nlohmann::json;

class PairSets : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("prism_pair_sets_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    o_.data_dir = dir_.string();
    o_.models_dir = (dir_ / "models").string();
    o_.eval_episodes = 3;
    o_.eval_seed = 1000;
    o_.train_episodes = 4;
    o_.train_seed = 0;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  json Job(const json& protocol) {
    contract::JobSpec j;
    j.task = "pusht";
    j.method = Method::kOracleMppi;
    j.k = 4;
    j.planner.samples = 4;
    j.planner.iterations = 1;
    j.seed = 0;
    j.first_episode = 0;
    j.episodes = 2;
    EXPECT_TRUE(j.protocol.ApplyJson(protocol).ok());
    j.protocol.budget = 2;
    return j.ToJson();
  }

  std::filesystem::path dir_;
  AssetOptions o_;
};

TEST_F(PairSets, ReferenceDrawsFromTheTrainingSetAndHeldoutNever) {
  EvalAssets assets(o_);
  auto eval = assets.PairSet("pusht", contract::PairSource::kEvalSet);
  auto train = assets.PairSet("pusht", contract::PairSource::kTrainSet);
  ASSERT_TRUE(eval.ok()) << eval.status().ToString();
  ASSERT_TRUE(train.ok()) << train.status().ToString();
  EXPECT_EQ((*eval)->episodes(), 3);
  EXPECT_EQ((*train)->episodes(), 4);
  EXPECT_EQ((*eval)->attributes()["seed"], 1000);
  EXPECT_EQ((*train)->attributes()["seed"], 0);
  EXPECT_EQ(std::filesystem::path((*train)->path()).filename(), "pusht-train.h5");

  for (const char* mode : {"heldout", "reference"}) {
    auto out = RunJob(Job({{"mode", mode}}), assets, 1, nullptr);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    const bool reference = std::string(mode) == "reference";
    const std::string path = out->run["eval_set"]["path"];
    EXPECT_EQ(std::filesystem::path(path).filename(), reference ? "pusht-train.h5" : "pusht-eval.h5") << mode;
    EXPECT_EQ(out->run["protocol"].value("mode", "heldout"), mode);
    const EpisodeDataset* used = reference ? *train : *eval;
    for (const json& r : out->records) {
      const int64_t start = r["start_row"], goal = r["goal_row"];
      EXPECT_LT(goal, used->frames());
      EXPECT_EQ(used->SimState(goal), used->SimState(start + 25)) << "the goal is 25 rows on in the pair set";
    }
  }
}

TEST_F(PairSets, AnExistingTrainingSetThatDoesNotMatchTheFlagsIsRefused) {
  {
    EvalAssets assets(o_);
    ASSERT_TRUE(assets.PairSet("pusht", contract::PairSource::kTrainSet).ok());
  }
  o_.train_episodes = 5;
  EvalAssets other(o_);
  auto r = other.PairSet("pusht", contract::PairSource::kTrainSet);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("--train-episodes 5"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("training set"), std::string::npos) << r.status().message();
}

TEST(AssetOptions, TrainingSetDefaultsAreTheShippedModelsSets) {
  AssetOptions o;  // ShippedDataSets: both tasks' v2 models (issue 12)
  EXPECT_EQ(o.TrainEpisodes("pusht"), 8500);
  EXPECT_EQ(o.TrainEpisodes("cube"), 5000);
  EXPECT_EQ(o.TrainRecipe("pusht"), "v2");
  EXPECT_EQ(o.EvalRecipe("pusht"), "v2");
  EXPECT_EQ(o.TrainRecipe("cube"), "v2");
  EXPECT_EQ(o.EvalRecipe("cube"), "v2");
  o.train_episodes = 7;
  o.eval_recipe = "v1";
  EXPECT_EQ(o.TrainEpisodes("cube"), 7);
  EXPECT_EQ(o.EvalRecipe("cube"), "v1");
  EXPECT_EQ(ShippedDataSets("pusht").CollectCommand("pusht", true, "data/pusht-train.h5"),
            "prism collect --task pusht --episodes 8500 --seed 0 --recipe v2 --out data/pusht-train.h5");
  EXPECT_EQ(ShippedDataSets("cube").CollectCommand("cube", false, "data/cube-eval.h5"),
            "prism collect --task cube --episodes 200 --seed 1000 --recipe v2 --out data/cube-eval.h5 --processes 2");
}

}  // namespace
}  // namespace prism::worker
