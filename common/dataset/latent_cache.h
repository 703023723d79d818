// Frozen-encoder latents of a dataset's frames: every frame encoded once with the
// Eigen engine (the very embeddings the planner sees), for training on top of a
// frozen encoder (stage 2 of the world model, the prior head).
//
// A cache file is HDF5 (readable with h5py): /z, float32 (frames, D), row r = z of
// frame r, plus the attributes format = "prism-latents-v1", wm_digest (FileDigest of
// the wm.safetensors that encoded it), dataset (path), dataset_frames, embed_dim. A
// cache is used only when its digest, frame count and width match; otherwise it is
// rebuilt (written as <path>.tmp and renamed, so a crash never leaves half a cache).
#pragma once

#include <Eigen/Core>
#include <string>

#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/nn/world_model.h"
#include "common/util/status.h"

namespace prism {

// (D, frames) latents of every frame of `data`, encoded on `threads` threads in chunks
// of 512 frames (pixels are read per chunk, never the whole set). The image size must
// match the world model's. *frames_per_second (optional) gets the encoding rate.
StatusOr<Eigen::MatrixXf> EncodeFrames(const WorldModel& wm, const EpisodeDataset& data, int threads, bool progress,
                                       double* frames_per_second = nullptr);

struct LatentCacheInfo {
  bool reused = false;           // read from an existing cache file
  double frames_per_second = 0;  // encoding rate when (re)built
  double seconds = 0;
  nlohmann::json ToJson() const {
    return {{"reused", reused}, {"frames_per_second", frames_per_second}, {"seconds", seconds}};
  }
};

// The cache file name for dataset `data_path` under a world model with FileDigest `wm_digest`:
// <stem>-<6 hex digits of the absolute path's hash>-<wm_digest>.z.h5 (two sets with one file name never share).
std::string LatentCacheName(const std::string& data_path, const std::string& wm_digest);

// The latents of `data` under the world model at `wm_path`: read from `cache_path` when
// it matches (see the header comment), else encoded and written there.
StatusOr<Eigen::MatrixXf> CachedLatents(const std::string& wm_path, const WorldModel& wm, const EpisodeDataset& data,
                                        const std::string& cache_path, int threads, bool progress,
                                        LatentCacheInfo* info = nullptr);

}  // namespace prism
