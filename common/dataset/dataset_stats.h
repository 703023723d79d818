// Summary statistics of an episode dataset: sizes, episode lengths and how far the
// manipulated object moves in `offset` env steps (the protocol's goal offset, 25), the
// quantity that says how much motion an evaluation pair asks for.
#pragma once

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/util/status.h"

namespace prism {

struct DatasetStats {
  int64_t episodes = 0, frames = 0;
  double mean_episode_length = 0;  // frames per episode (steps + 1)
  int64_t min_episode_length = 0, max_episode_length = 0;
  // Over every row r with r + offset in the same episode: mean and median Euclidean distance
  // of the object's position (Task::ObjectPositionColumns) between r and r + offset.
  double mean_displacement = 0, median_displacement = 0;
  int64_t displacement_pairs = 0;
  nlohmann::json ToJson() const;
};

// `task` names the columns (the dataset's own "task" attribute when empty).
StatusOr<DatasetStats> ComputeDatasetStats(const EpisodeDataset& data, int offset, const std::string& task = "");

}  // namespace prism
