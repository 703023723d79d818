// Episode datasets in HDF5 (libhdf5), readable with h5py. Layout (docs/datasets.md):
//
//   /pixels      uint8   (N, P, P, 3)  every env step's RGB observation, chunked + deflate
//   /action      float32 (N, A)        raw env action taken at that step; NaN at an episode's last frame
//   /state       float32 (N, S)        the task's low-dimensional ObservationState()
//   /sim_state   float64 (N, F)        the full simulator state (Task::SetState restores it exactly)
//   /ep_offset   int64   (E,)          first row of each episode
//   /ep_len      int64   (E,)          frames in each episode
//   /ep_success  uint8   (E,)          whether the expert reached its goal
//   attributes on /: task, seed, image_size, episodes, frames, expert_success_rate, git_commit, ...
//
// Every env step is stored (the world model samples frames B apart; the prior needs every action).
// EpisodeWriter appends episodes in order into "<path>.tmp" and renames it to <path> on Finish(),
// so an interrupted run never leaves a file that looks complete.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/tasks/task.h"
#include "common/util/image.h"
#include "common/util/status.h"

namespace prism {

// The Debian libhdf5 is not built thread-safe, and one process may hold several datasets (the embedded
// cluster of prism reproduce runs several workers, which open, generate and read sets concurrently): every
// EpisodeWriter / EpisodeDataset call into libhdf5 holds this process-wide lock.
std::recursive_mutex& Hdf5Mutex();

// One episode in memory, as the collector builds it.
struct Episode {
  int image_size = 0;
  std::vector<uint8_t> pixels;       // frames * P * P * 3
  std::vector<float> actions;        // frames * A (last frame's action NaN)
  std::vector<float> states;         // frames * S
  std::vector<double> sim_states;    // frames * F
  int frames = 0;
  bool expert_success = false;
};

class EpisodeWriter {
 public:
  // Creates "<path>.tmp". Dimensions are fixed by the first episode's sizes.
  static StatusOr<std::unique_ptr<EpisodeWriter>> Create(const std::string& path, int image_size, int action_dim,
                                                         int state_dim, int sim_state_dim);
  ~EpisodeWriter();  // closes and deletes the temporary file unless Finish() succeeded

  Status Append(const Episode& episode);
  // Writes the episode index arrays and the attributes, closes, renames to the final path.
  // Values of `attributes` may be strings, integers or numbers.
  Status Finish(const nlohmann::json& attributes);

  int64_t frames() const { return frames_; }
  int64_t episodes() const { return static_cast<int64_t>(ep_len_.size()); }
  const std::string& temp_path() const { return temp_path_; }

 private:
  EpisodeWriter() = default;
  std::string path_, temp_path_;
  int64_t file_ = -1;
  int64_t d_pixels_ = -1, d_action_ = -1, d_state_ = -1, d_sim_ = -1;
  int image_size_ = 0, action_dim_ = 0, state_dim_ = 0, sim_dim_ = 0;
  int64_t frames_ = 0;
  std::vector<int64_t> ep_offset_, ep_len_;
  std::vector<uint8_t> ep_success_;
  bool finished_ = false;
};

// Read access to a dataset. Small arrays (actions, states, sim states, episode
// index) are loaded at open; pixels are read on demand.
class EpisodeDataset {
 public:
  static StatusOr<std::unique_ptr<EpisodeDataset>> Open(const std::string& path);
  ~EpisodeDataset();

  const std::string& path() const { return path_; }
  int64_t frames() const { return frames_; }
  int64_t episodes() const { return static_cast<int64_t>(ep_len_.size()); }
  int image_size() const { return image_size_; }
  int action_dim() const { return action_dim_; }
  const std::vector<int64_t>& ep_offset() const { return ep_offset_; }
  const std::vector<int64_t>& ep_len() const { return ep_len_; }
  const std::vector<uint8_t>& ep_success() const { return ep_success_; }
  // Row-major (frames x A) and (frames x S) and (frames x F).
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& actions() const { return actions_; }
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& states() const { return states_; }
  TaskState SimState(int64_t row) const;
  // The episode holding `row` (0 <= row < frames()); its first row is ep_offset()[EpisodeOfRow(row)].
  int64_t EpisodeOfRow(int64_t row) const;
  // Pixels of rows [row, row + count) into out (count * P * P * 3 bytes).
  Status ReadPixels(int64_t row, int64_t count, uint8_t* out) const;
  Status ReadImage(int64_t row, Image* out) const;
  // String/number attributes of the root group.
  const nlohmann::json& attributes() const { return attributes_; }
  std::string task() const;

 private:
  EpisodeDataset() = default;
  std::string path_;
  int64_t file_ = -1, d_pixels_ = -1;
  int64_t frames_ = 0;
  int image_size_ = 0, action_dim_ = 0;
  std::vector<int64_t> ep_offset_, ep_len_;
  std::vector<uint8_t> ep_success_;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> actions_, states_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> sim_states_;
  nlohmann::json attributes_;
};

}  // namespace prism
