// What a worker loads to run jobs: evaluation sets and models, cached for the
// life of the process (read-only after loading, shared by all episode threads).
//
// Evaluation sets live at <data_dir>/<task>-eval.h5. A missing one is made
// here, deterministically, with Collect(task, eval_episodes, eval_seed,
// image_size, eval_recipe): under an exclusive flock on <data_dir>/.<task>-eval.lock (so
// two workers on one machine don't both make it), written to a temporary file
// and renamed into place by the dataset writer. The same flags give the same
// file on every machine. An existing file whose seed or episode count differs
// from the flags is refused (delete it or pass matching flags).
//
// Models: <dir>/wm.safetensors (+ prior.safetensors when the method uses the
// prior); dir is the sweep's "models" entry for the task, else <models_dir>/<task>.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/evaluation/evaluation.h"

namespace prism::worker {

struct AssetOptions {
  std::string data_dir = "data";
  std::string models_dir = "models";
  int eval_episodes = 200;
  uint64_t eval_seed = 1000;
  int eval_image_size = 64;
  // The collection recipe of a generated evaluation set (common/dataset/collect.h: v1 matches the shipped
  // models' evaluation set; v2 the reference's pace). An existing file with another "recipe" is refused.
  std::string eval_recipe = "v1";
  int collect_threads = 1;
};

class EvalAssets {
 public:
  explicit EvalAssets(AssetOptions options) : options_(std::move(options)) {}

  StatusOr<const EpisodeDataset*> EvalSet(const std::string& task);
  // `dir_override`: the sweep's models entry (empty: <models_dir>/<task>).
  StatusOr<ModelBundle> Models(const std::string& task, const std::string& dir_override, bool need_prior);
  // {"path", "seed", "episodes", "frames", "image_size"} of a loaded set.
  nlohmann::json Describe(const EpisodeDataset& data) const;
  std::string EvalSetPath(const std::string& task) const;

 private:
  Status Generate(const std::string& task, const std::string& path);
  AssetOptions options_;
  std::mutex mu_;
  std::map<std::string, std::unique_ptr<EpisodeDataset>> sets_;
  std::map<std::string, ModelBundle> models_;
};

}  // namespace prism::worker
