#include "common/dataset/dataset_stats.h"

#include <algorithm>
#include <cmath>

namespace prism {

nlohmann::json DatasetStats::ToJson() const {
  return {{"episodes", episodes},
          {"frames", frames},
          {"mean_episode_length", mean_episode_length},
          {"min_episode_length", min_episode_length},
          {"max_episode_length", max_episode_length},
          {"mean_displacement", mean_displacement},
          {"median_displacement", median_displacement},
          {"displacement_pairs", displacement_pairs}};
}

StatusOr<DatasetStats> ComputeDatasetStats(const EpisodeDataset& data, int offset, const std::string& task_name) {
  if (offset < 1) return InvalidArgument("dataset stats: the offset must be >= 1");
  const std::string name = task_name.empty() ? data.task() : task_name;
  PRISM_ASSIGN_OR_RETURN(auto task, MakeTask(name));
  const std::vector<int> cols = task->ObjectPositionColumns();
  for (int c : cols)
    if (c >= data.states().cols())
      return InvalidArgument("dataset '" + data.path() + "' has " + std::to_string(data.states().cols()) +
                             " state columns; task '" + name + "' needs column " + std::to_string(c));
  DatasetStats s;
  s.episodes = data.episodes();
  s.frames = data.frames();
  s.mean_episode_length = s.episodes ? static_cast<double>(s.frames) / s.episodes : 0;
  if (s.episodes) {
    s.min_episode_length = *std::min_element(data.ep_len().begin(), data.ep_len().end());
    s.max_episode_length = *std::max_element(data.ep_len().begin(), data.ep_len().end());
  }
  std::vector<double> d;
  for (int64_t e = 0; e < data.episodes(); ++e) {
    const int64_t off = data.ep_offset()[e], len = data.ep_len()[e];
    for (int64_t r = off; r + offset < off + len; ++r) {
      double sq = 0;
      for (int c : cols) {
        const double x = data.states()(r + offset, c) - data.states()(r, c);
        sq += x * x;
      }
      d.push_back(std::sqrt(sq));
    }
  }
  s.displacement_pairs = static_cast<int64_t>(d.size());
  if (!d.empty()) {
    double sum = 0;
    for (double x : d) sum += x;
    s.mean_displacement = sum / d.size();
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    s.median_displacement = d[d.size() / 2];
  }
  return s;
}

}  // namespace prism
