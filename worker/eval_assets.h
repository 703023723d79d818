// What a worker loads to run jobs: the sets start/goal pairs come from and models,
// cached for the life of the process (read-only after loading, shared by all episode threads).
//
// Evaluation sets live at <data_dir>/<task>-eval.h5; training sets, which the reference
// protocol draws its pairs from (protocol.pairs = "train"), at <data_dir>/<task>-train.h5.
// A missing one is made here, deterministically, with Collect(task, episodes, seed,
// image_size, recipe) from the --eval-* or --train-* flags: under an exclusive flock on
// <data_dir>/.<task>-eval.lock (.<task>-train.lock) (so two workers on one machine don't
// both make it), written to a temporary file and renamed into place by the dataset writer.
// The same flags give the same file on every machine. An existing file whose seed,
// episode count or recipe differs from the flags is refused (delete it or pass matching
// flags). The defaults remake the shipped models' sets (ShippedDataSets in
// common/dataset/collect.h: PushT recipe v2 with 8,500 training episodes, Cube v2 with 5,000).
//
// Models: a job names a model set (common/contract/model_ref.h), loaded from
// <models_dir>/<name>/wm.safetensors (+ prior.safetensors when the method uses the
// prior); without a name, the set named after the task. The files' SHA-256 digests
// are taken when a set is first loaded, kept with it, checked against a job's pin
// and reported with every job that used them.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "common/contract/eval_protocol.h"
#include "common/contract/model_ref.h"
#include "common/dataset/episode_dataset.h"
#include "common/evaluation/evaluation.h"

namespace prism::worker {

struct AssetOptions {
  std::string data_dir = "data";
  std::string models_dir = "models";
  int eval_episodes = 200;
  uint64_t eval_seed = 1000;
  int eval_image_size = 64;
  // The collection recipe of a generated evaluation set (common/dataset/collect.h: v1, v2; empty: the task's
  // shipped set's). An existing file with another "recipe" is refused.
  std::string eval_recipe;
  int collect_threads = 1;
  // The training set (reference protocol): episodes (0: the task's shipped default), seed, recipe (empty: the
  // shipped default).
  int train_episodes = 0;
  uint64_t train_seed = 0;
  std::string train_recipe;
  int TrainEpisodes(const std::string& task) const;
  std::string TrainRecipe(const std::string& task) const;
  std::string EvalRecipe(const std::string& task) const;
};

// A loaded model set and the digests of the files it was loaded from.
struct LoadedModels {
  std::string name;  // the model-set name
  std::string dir;   // <models_dir>/<name>
  ModelBundle bundle;
  contract::ModelSetDigest digest;
  // {"name", "sha256" (the set digest), "files": {file: sha256}}: what a completed job reports.
  nlohmann::json ToJson() const;
};

class EvalAssets {
 public:
  explicit EvalAssets(AssetOptions options) : options_(std::move(options)) {}

  StatusOr<const EpisodeDataset*> EvalSet(const std::string& task);
  // The set a job's start/goal pairs come from: the evaluation set or the training set.
  StatusOr<const EpisodeDataset*> PairSet(const std::string& task, contract::PairSource role);
  // The model set `ref` names under --models-dir, with the files `method` needs (ModelBundle::LoadFor). A pinned
  // digest that differs from the files' is FailedPrecondition naming both digests.
  StatusOr<LoadedModels> Models(const contract::ModelRef& ref, Method method);
  // {"path", "seed", "episodes", "frames", "image_size"} of a loaded set.
  nlohmann::json Describe(const EpisodeDataset& data) const;
  std::string EvalSetPath(const std::string& task) const;
  std::string TrainSetPath(const std::string& task) const;

 private:
  struct SetSpec {
    std::string what, flag, path;  // "evaluation set", "--eval", <data_dir>/<task>-eval.h5
    int episodes;
    uint64_t seed;
    std::string recipe;
  };
  SetSpec Spec(const std::string& task, contract::PairSource role) const;
  Status Generate(const std::string& task, const SetSpec& spec);
  AssetOptions options_;
  std::mutex mu_;
  std::map<std::string, std::unique_ptr<EpisodeDataset>> sets_;  // by task (+ "#train")
  std::map<std::string, LoadedModels> models_;  // by name (+ "#prior")
};

}  // namespace prism::worker
