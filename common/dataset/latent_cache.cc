#include "common/dataset/latent_cache.h"

#include <hdf5.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <vector>

#include "common/util/file_io.h"
#include "common/util/progress.h"
#include "common/util/thread_pool.h"

namespace prism {
namespace {

constexpr const char* kFormat = "prism-latents-v1";

void WriteStringAttribute(hid_t obj, const char* key, const std::string& s) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, s.empty() ? 1 : s.size());
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  hid_t a = H5Acreate2(obj, key, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, s.empty() ? "" : s.c_str());
  H5Aclose(a);
  H5Tclose(type);
  H5Sclose(space);
}

void WriteIntAttribute(hid_t obj, const char* key, int64_t x) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, key, H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &x);
  H5Aclose(a);
  H5Sclose(space);
}

// "" when the attribute is missing or not a string.
std::string ReadStringAttribute(hid_t obj, const char* key) {
  if (H5Aexists(obj, key) <= 0) return "";
  hid_t a = H5Aopen(obj, key, H5P_DEFAULT);
  hid_t type = H5Aget_type(a);
  std::string s;
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0) {
    s.resize(H5Tget_size(type));
    H5Aread(a, type, s.data());
    while (!s.empty() && s.back() == '\0') s.pop_back();
  }
  H5Tclose(type);
  H5Aclose(a);
  return s;
}

int64_t ReadIntAttribute(hid_t obj, const char* key) {
  if (H5Aexists(obj, key) <= 0) return -1;
  hid_t a = H5Aopen(obj, key, H5P_DEFAULT);
  int64_t x = -1;
  if (H5Aread(a, H5T_NATIVE_INT64, &x) < 0) x = -1;
  H5Aclose(a);
  return x;
}

// The cached (D, frames) matrix, or an empty matrix when the file is absent or does not match.
Eigen::MatrixXf ReadCache(const std::string& path, const std::string& digest, int64_t frames, int d) {
  if (!std::filesystem::exists(path)) return {};
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return {};
  Eigen::MatrixXf z;
  if (ReadStringAttribute(file, "format") == kFormat && ReadStringAttribute(file, "wm_digest") == digest &&
      ReadIntAttribute(file, "dataset_frames") == frames && ReadIntAttribute(file, "embed_dim") == d) {
    hid_t dset = H5Dopen2(file, "z", H5P_DEFAULT);
    if (dset >= 0) {
      hid_t space = H5Dget_space(dset);
      hsize_t dims[2] = {0, 0};
      if (H5Sget_simple_extent_ndims(space) == 2) H5Sget_simple_extent_dims(space, dims, nullptr);
      H5Sclose(space);
      if (dims[0] == static_cast<hsize_t>(frames) && dims[1] == static_cast<hsize_t>(d)) {
        z.resize(d, frames);  // column-major (D, frames) = row-major (frames, D)
        if (H5Dread(dset, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, z.data()) < 0) z.resize(0, 0);
      }
      H5Dclose(dset);
    }
  }
  H5Fclose(file);
  return z;
}

Status WriteCache(const std::string& path, const Eigen::MatrixXf& z, const std::string& digest,
                  const std::string& dataset) {
  PRISM_RETURN_IF_ERROR(MakeParents(path));
  const std::string tmp = path + ".tmp";
  hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) return FailedPrecondition("cannot create the latent cache '" + tmp + "'");
  hsize_t dims[2] = {static_cast<hsize_t>(z.cols()), static_cast<hsize_t>(z.rows())};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(plist, false);
  hid_t dset = H5Dcreate2(file, "z", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, plist, H5P_DEFAULT);
  herr_t err = dset < 0 ? -1 : H5Dwrite(dset, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, z.data());
  if (dset >= 0) H5Dclose(dset);
  H5Pclose(plist);
  H5Sclose(space);
  WriteStringAttribute(file, "format", kFormat);
  WriteStringAttribute(file, "wm_digest", digest);
  WriteStringAttribute(file, "dataset", dataset);
  WriteIntAttribute(file, "dataset_frames", z.cols());
  WriteIntAttribute(file, "embed_dim", z.rows());
  if (H5Fclose(file) < 0) err = -1;
  if (err < 0) {
    std::filesystem::remove(tmp);
    return DataLoss("cannot write the latent cache '" + tmp + "' (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return DataLoss("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  return Status::Ok();
}

}  // namespace

StatusOr<Eigen::MatrixXf> EncodeFrames(const WorldModel& wm, const EpisodeDataset& ds, int threads, bool progress,
                                       double* frames_per_second) {
  const WorldModelConfig& wc = wm.config();
  if (wc.image_size != ds.image_size())
    return InvalidArgument("encode: world model takes " + std::to_string(wc.image_size) + " px frames, dataset '" +
                           ds.path() + "' has " + std::to_string(ds.image_size()) + " px");
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t n = ds.frames();
  Eigen::MatrixXf feats(wc.embed_dim, n);
  threads = std::max(1, threads);
  std::vector<EncoderWorkspace> ws(threads);
  const int64_t chunk = 512;
  ProgressBar bar("encoding " + std::filesystem::path(ds.path()).filename().string(), n, progress);
  std::vector<uint8_t> buf;
  for (int64_t r0 = 0; r0 < n; r0 += chunk) {
    const int64_t cnt = std::min(chunk, n - r0);
    buf.resize(static_cast<size_t>(cnt) * wc.image_size * wc.image_size * 3);
    PRISM_RETURN_IF_ERROR(ds.ReadPixels(r0, cnt, buf.data()));
    std::vector<Status> errs(cnt);
    ParallelFor(static_cast<int>(cnt), threads, [&](int i, int w) {
      Image img(wc.image_size, wc.image_size);
      std::copy_n(buf.data() + static_cast<size_t>(i) * img.rgb.size(), img.rgb.size(), img.rgb.begin());
      Eigen::VectorXf z;
      errs[i] = wm.Encode(img, &ws[w], &z);
      feats.col(r0 + i) = z;
    });
    for (const Status& s : errs) PRISM_RETURN_IF_ERROR(s);
    bar.Update(r0 + cnt);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.Finish(std::to_string(static_cast<long>(n / std::max(secs, 1e-9))) + " frames/s");
  if (frames_per_second) *frames_per_second = n / std::max(secs, 1e-9);
  return feats;
}

std::string LatentCacheName(const std::string& data_path, const std::string& wm_digest) {
  uint64_t h = kFnvOffset;
  for (char ch : std::filesystem::absolute(data_path).string()) {
    h ^= static_cast<unsigned char>(ch);
    h *= 1099511628211ull;
  }
  return std::filesystem::path(data_path).stem().string() + "-" + Hex12(h).substr(0, 6) + "-" + wm_digest + ".z.h5";
}

StatusOr<Eigen::MatrixXf> CachedLatents(const std::string& wm_path, const WorldModel& wm, const EpisodeDataset& data,
                                        const std::string& cache_path, int threads, bool progress, LatentCacheInfo* info) {
  const auto t0 = std::chrono::steady_clock::now();
  PRISM_ASSIGN_OR_RETURN(std::string digest, FileDigest(wm_path));
  LatentCacheInfo local;
  Eigen::MatrixXf z = ReadCache(cache_path, digest, data.frames(), wm.config().embed_dim);
  if (z.size() > 0) {
    local.reused = true;
  } else {
    PRISM_ASSIGN_OR_RETURN(z, EncodeFrames(wm, data, threads, progress, &local.frames_per_second));
    PRISM_RETURN_IF_ERROR(WriteCache(cache_path, z, digest, data.path()));
  }
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (info) *info = local;
  return z;
}

}  // namespace prism
