#include "common/dataset/episode_dataset.h"

#include <algorithm>

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <type_traits>

static_assert(std::is_same_v<hid_t, int64_t>, "HDF5 >= 1.10 uses 64-bit hid_t");

namespace prism {

std::recursive_mutex& Hdf5Mutex() {
  static std::recursive_mutex mu;
  return mu;
}

}  // namespace prism

namespace prism {
namespace {

// HDF5 prints its own error stack by default; we report through Status instead.
void SilenceHdf5() {
  static bool done = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
}

hid_t CreateExtendible(hid_t file, const char* name, hid_t type, std::vector<hsize_t> row_shape,
                       hsize_t chunk_rows, int deflate) {
  std::vector<hsize_t> dims = {0}, maxdims = {H5S_UNLIMITED}, chunk = {chunk_rows};
  for (hsize_t d : row_shape) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
  hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(plist, false);  // no timestamps: the same episodes give the same bytes
  H5Pset_chunk(plist, static_cast<int>(chunk.size()), chunk.data());
  if (deflate > 0) {
    H5Pset_shuffle(plist);
    H5Pset_deflate(plist, static_cast<unsigned>(deflate));
  }
  hid_t d = H5Dcreate2(file, name, type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
  H5Pclose(plist);
  H5Sclose(space);
  return d;
}

Status AppendRows(hid_t dset, hid_t type, int64_t old_rows, int64_t rows, std::vector<hsize_t> row_shape,
                  const void* data, const char* name) {
  if (rows == 0) return Status::Ok();
  std::vector<hsize_t> size = {static_cast<hsize_t>(old_rows + rows)}, start = {static_cast<hsize_t>(old_rows)},
                       count = {static_cast<hsize_t>(rows)};
  for (hsize_t d : row_shape) {
    size.push_back(d);
    start.push_back(0);
    count.push_back(d);
  }
  if (H5Dset_extent(dset, size.data()) < 0) return DataLoss(std::string("HDF5: cannot extend /") + name);
  hid_t fspace = H5Dget_space(dset);
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hid_t mspace = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  const herr_t err = H5Dwrite(dset, type, mspace, fspace, H5P_DEFAULT, data);
  H5Sclose(mspace);
  H5Sclose(fspace);
  if (err < 0) return DataLoss(std::string("HDF5: write to /") + name + " failed (disk full?)");
  return Status::Ok();
}

Status WriteVector(hid_t file, const char* name, hid_t type, size_t n, const void* data) {
  hsize_t dims[1] = {n};
  hid_t space = H5Screate_simple(1, dims, nullptr);
  hid_t plist = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(plist, false);
  hid_t d = H5Dcreate2(file, name, type, space, H5P_DEFAULT, plist, H5P_DEFAULT);
  H5Pclose(plist);
  herr_t err = d < 0 ? -1 : (n ? H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : 0);
  if (d >= 0) H5Dclose(d);
  H5Sclose(space);
  return err < 0 ? DataLoss(std::string("HDF5: cannot write /") + name) : Status::Ok();
}

void WriteAttribute(hid_t obj, const std::string& key, const nlohmann::json& v) {
  hid_t space = H5Screate(H5S_SCALAR);
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, s.empty() ? 1 : s.size());
    H5Tset_strpad(type, H5T_STR_NULLPAD);
    hid_t a = H5Acreate2(obj, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, type, s.empty() ? "" : s.c_str());
    H5Aclose(a);
    H5Tclose(type);
  } else if (v.is_number_integer() || v.is_boolean()) {
    const int64_t x = v.is_boolean() ? int64_t{v.get<bool>()} : v.get<int64_t>();
    hid_t a = H5Acreate2(obj, key.c_str(), H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT64, &x);
    H5Aclose(a);
  } else if (v.is_number()) {
    const double x = v.get<double>();
    hid_t a = H5Acreate2(obj, key.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &x);
    H5Aclose(a);
  } else {
    WriteAttribute(obj, key, nlohmann::json(v.dump()));  // arrays/objects as JSON text
  }
  H5Sclose(space);
}

herr_t ReadAttributeCallback(hid_t loc, const char* name, const H5A_info_t*, void* op) {
  auto* out = static_cast<nlohmann::json*>(op);
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  hid_t type = H5Aget_type(a);
  const H5T_class_t cls = H5Tget_class(type);
  if (cls == H5T_STRING) {
    std::string s;
    if (H5Tis_variable_str(type) > 0) {
      char* p = nullptr;
      hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, H5T_VARIABLE);
      if (H5Aread(a, mt, &p) >= 0 && p) s = p;
      if (p) H5free_memory(p);
      H5Tclose(mt);
    } else {
      s.resize(H5Tget_size(type));
      H5Aread(a, type, s.data());
      while (!s.empty() && s.back() == '\0') s.pop_back();
    }
    (*out)[name] = s;
  } else if (cls == H5T_INTEGER) {
    int64_t x = 0;
    H5Aread(a, H5T_NATIVE_INT64, &x);
    (*out)[name] = x;
  } else if (cls == H5T_FLOAT) {
    double x = 0;
    H5Aread(a, H5T_NATIVE_DOUBLE, &x);
    (*out)[name] = x;
  }
  H5Tclose(type);
  H5Aclose(a);
  return 0;
}

// Reads a whole dataset of `rows` x `cols` into out, checking its rank and shape.
template <typename T>
Status ReadMatrix(hid_t file, const std::string& path, const char* name, hid_t type, int64_t* rows, int64_t* cols,
                  std::vector<T>* out) {
  hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  if (d < 0) return DataLoss("dataset '" + path + "' has no /" + name + " (not a prism dataset?)");
  hid_t space = H5Dget_space(d);
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dims[4] = {0, 1, 1, 1};
  if (rank < 1 || rank > 2) {
    H5Sclose(space);
    H5Dclose(d);
    return DataLoss("dataset '" + path + "': /" + name + " has rank " + std::to_string(rank));
  }
  H5Sget_simple_extent_dims(space, dims, nullptr);
  *rows = static_cast<int64_t>(dims[0]);
  *cols = rank == 2 ? static_cast<int64_t>(dims[1]) : 1;
  out->resize(static_cast<size_t>(*rows * *cols));
  herr_t err = out->empty() ? 0 : H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data());
  H5Sclose(space);
  H5Dclose(d);
  if (err < 0) return DataLoss("dataset '" + path + "': cannot read /" + name + " (truncated file?)");
  return Status::Ok();
}

}  // namespace

StatusOr<std::unique_ptr<EpisodeWriter>> EpisodeWriter::Create(const std::string& path, int image_size,
                                                               int action_dim, int state_dim, int sim_state_dim) {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  SilenceHdf5();
  std::unique_ptr<EpisodeWriter> w(new EpisodeWriter());
  w->path_ = path;
  w->temp_path_ = path + ".tmp";
  w->image_size_ = image_size;
  w->action_dim_ = action_dim;
  w->state_dim_ = state_dim;
  w->sim_dim_ = sim_state_dim;
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::exists(parent))
    return NotFound("output directory '" + parent.string() + "' does not exist");
  w->file_ = H5Fcreate(w->temp_path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (w->file_ < 0) return NotFound("cannot create '" + w->temp_path_ + "'");
  const hsize_t p = static_cast<hsize_t>(image_size);
  w->d_pixels_ = CreateExtendible(w->file_, "pixels", H5T_NATIVE_UINT8, {p, p, 3}, 32, 4);
  w->d_action_ = CreateExtendible(w->file_, "action", H5T_NATIVE_FLOAT, {static_cast<hsize_t>(action_dim)}, 4096, 0);
  w->d_state_ = CreateExtendible(w->file_, "state", H5T_NATIVE_FLOAT, {static_cast<hsize_t>(state_dim)}, 4096, 0);
  w->d_sim_ = CreateExtendible(w->file_, "sim_state", H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(sim_state_dim)}, 1024, 0);
  if (w->d_pixels_ < 0 || w->d_action_ < 0 || w->d_state_ < 0 || w->d_sim_ < 0)
    return Internal("HDF5: cannot create datasets in '" + w->temp_path_ + "'");
  return w;
}

EpisodeWriter::~EpisodeWriter() {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  for (int64_t d : {d_pixels_, d_action_, d_state_, d_sim_})
    if (d >= 0) H5Dclose(d);
  if (file_ >= 0) H5Fclose(file_);
  if (!finished_) {
    std::error_code ec;
    std::filesystem::remove(temp_path_, ec);
  }
}

Status EpisodeWriter::Append(const Episode& e) {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  if (finished_) return FailedPrecondition("EpisodeWriter: Append after Finish");
  const int64_t n = e.frames;
  const size_t px = static_cast<size_t>(image_size_) * image_size_ * 3;
  if (e.image_size != image_size_ || e.pixels.size() != px * n || e.actions.size() != static_cast<size_t>(n * action_dim_) ||
      e.states.size() != static_cast<size_t>(n * state_dim_) || e.sim_states.size() != static_cast<size_t>(n * sim_dim_))
    return InvalidArgument("EpisodeWriter: episode arrays do not match the dataset's dimensions");
  const hsize_t p = static_cast<hsize_t>(image_size_);
  PRISM_RETURN_IF_ERROR(AppendRows(d_pixels_, H5T_NATIVE_UINT8, frames_, n, {p, p, 3}, e.pixels.data(), "pixels"));
  PRISM_RETURN_IF_ERROR(AppendRows(d_action_, H5T_NATIVE_FLOAT, frames_, n, {static_cast<hsize_t>(action_dim_)},
                                   e.actions.data(), "action"));
  PRISM_RETURN_IF_ERROR(AppendRows(d_state_, H5T_NATIVE_FLOAT, frames_, n, {static_cast<hsize_t>(state_dim_)},
                                   e.states.data(), "state"));
  PRISM_RETURN_IF_ERROR(AppendRows(d_sim_, H5T_NATIVE_DOUBLE, frames_, n, {static_cast<hsize_t>(sim_dim_)},
                                   e.sim_states.data(), "sim_state"));
  ep_offset_.push_back(frames_);
  ep_len_.push_back(n);
  ep_success_.push_back(e.expert_success ? 1 : 0);
  frames_ += n;
  return Status::Ok();
}

Status EpisodeWriter::Finish(const nlohmann::json& attributes) {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  if (finished_) return FailedPrecondition("EpisodeWriter: Finish called twice");
  PRISM_RETURN_IF_ERROR(WriteVector(file_, "ep_offset", H5T_NATIVE_INT64, ep_offset_.size(), ep_offset_.data()));
  PRISM_RETURN_IF_ERROR(WriteVector(file_, "ep_len", H5T_NATIVE_INT64, ep_len_.size(), ep_len_.data()));
  PRISM_RETURN_IF_ERROR(WriteVector(file_, "ep_success", H5T_NATIVE_UINT8, ep_success_.size(), ep_success_.data()));
  nlohmann::json attrs = attributes;
  attrs["format"] = "prism-episodes-v1";
  attrs["episodes"] = episodes();
  attrs["frames"] = frames_;
  attrs["image_size"] = image_size_;
  for (const auto& [k, v] : attrs.items()) WriteAttribute(file_, k, v);
  for (int64_t* d : {&d_pixels_, &d_action_, &d_state_, &d_sim_}) {
    H5Dclose(*d);
    *d = -1;
  }
  const herr_t err = H5Fclose(file_);
  file_ = -1;
  if (err < 0) return DataLoss("HDF5: closing '" + temp_path_ + "' failed");
  std::error_code ec;
  std::filesystem::rename(temp_path_, path_, ec);
  if (ec) return DataLoss("cannot rename '" + temp_path_ + "' to '" + path_ + "': " + ec.message());
  finished_ = true;
  return Status::Ok();
}

StatusOr<std::unique_ptr<EpisodeDataset>> EpisodeDataset::Open(const std::string& path) {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  SilenceHdf5();
  if (!std::filesystem::exists(path)) return NotFound("dataset '" + path + "' does not exist (run prism collect)");
  std::unique_ptr<EpisodeDataset> ds(new EpisodeDataset());
  ds->path_ = path;
  ds->file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (ds->file_ < 0) return DataLoss("'" + path + "' is not a readable HDF5 file");
  H5Aiterate2(ds->file_, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, ReadAttributeCallback, &ds->attributes_);
  int64_t rows = 0, cols = 0;
  std::vector<float> f;
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "action", H5T_NATIVE_FLOAT, &rows, &cols, &f));
  ds->frames_ = rows;
  ds->action_dim_ = static_cast<int>(cols);
  ds->actions_ = Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(f.data(), rows, cols);
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "state", H5T_NATIVE_FLOAT, &rows, &cols, &f));
  if (rows != ds->frames_) return DataLoss("dataset '" + path + "': /state has " + std::to_string(rows) + " rows, /action " + std::to_string(ds->frames_));
  ds->states_ = Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(f.data(), rows, cols);
  std::vector<double> dd;
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "sim_state", H5T_NATIVE_DOUBLE, &rows, &cols, &dd));
  if (rows != ds->frames_) return DataLoss("dataset '" + path + "': /sim_state rows differ from /action");
  ds->sim_states_ = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(dd.data(), rows, cols);
  std::vector<int64_t> iv;
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "ep_offset", H5T_NATIVE_INT64, &rows, &cols, &ds->ep_offset_));
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "ep_len", H5T_NATIVE_INT64, &rows, &cols, &ds->ep_len_));
  PRISM_RETURN_IF_ERROR(ReadMatrix(ds->file_, path, "ep_success", H5T_NATIVE_UINT8, &rows, &cols, &ds->ep_success_));
  if (ds->ep_offset_.size() != ds->ep_len_.size()) return DataLoss("dataset '" + path + "': ep_offset and ep_len differ in length");
  int64_t expect = 0;
  for (size_t e = 0; e < ds->ep_len_.size(); ++e) {
    if (ds->ep_offset_[e] != expect || ds->ep_len_[e] < 1)
      return DataLoss("dataset '" + path + "': episode index is inconsistent at episode " + std::to_string(e));
    expect += ds->ep_len_[e];
  }
  if (expect != ds->frames_) return DataLoss("dataset '" + path + "': episodes cover " + std::to_string(expect) + " of " + std::to_string(ds->frames_) + " frames");
  ds->d_pixels_ = H5Dopen2(ds->file_, "pixels", H5P_DEFAULT);
  if (ds->d_pixels_ < 0) return DataLoss("dataset '" + path + "' has no /pixels");
  hid_t space = H5Dget_space(ds->d_pixels_);
  hsize_t dims[4] = {0, 0, 0, 0};
  const int rank = H5Sget_simple_extent_ndims(space);
  H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  if (rank != 4 || dims[0] != static_cast<hsize_t>(ds->frames_) || dims[1] != dims[2] || dims[3] != 3)
    return DataLoss("dataset '" + path + "': /pixels must be (frames, P, P, 3)");
  ds->image_size_ = static_cast<int>(dims[1]);
  return ds;
}

EpisodeDataset::~EpisodeDataset() {
  std::lock_guard hdf5_lock(Hdf5Mutex());
  if (d_pixels_ >= 0) H5Dclose(d_pixels_);
  if (file_ >= 0) H5Fclose(file_);
}

TaskState EpisodeDataset::SimState(int64_t row) const {
  const auto r = sim_states_.row(row);
  return TaskState(r.data(), r.data() + r.size());
}

int64_t EpisodeDataset::EpisodeOfRow(int64_t row) const {
  return std::upper_bound(ep_offset_.begin(), ep_offset_.end(), row) - ep_offset_.begin() - 1;
}

Status EpisodeDataset::ReadPixels(int64_t row, int64_t count, uint8_t* out) const {
  if (row < 0 || count < 0 || row + count > frames_)
    return OutOfRange("pixels rows [" + std::to_string(row) + ", " + std::to_string(row + count) + ") outside " +
                      std::to_string(frames_) + " frames");
  std::lock_guard lock(Hdf5Mutex());
  const hsize_t p = static_cast<hsize_t>(image_size_);
  hsize_t start[4] = {static_cast<hsize_t>(row), 0, 0, 0}, cnt[4] = {static_cast<hsize_t>(count), p, p, 3};
  hid_t fspace = H5Dget_space(d_pixels_);
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr);
  hid_t mspace = H5Screate_simple(4, cnt, nullptr);
  const herr_t err = H5Dread(d_pixels_, H5T_NATIVE_UINT8, mspace, fspace, H5P_DEFAULT, out);
  H5Sclose(mspace);
  H5Sclose(fspace);
  return err < 0 ? DataLoss("dataset '" + path_ + "': cannot read pixels") : Status::Ok();
}

Status EpisodeDataset::ReadImage(int64_t row, Image* out) const {
  *out = Image(image_size_, image_size_);
  return ReadPixels(row, 1, out->rgb.data());
}

std::string EpisodeDataset::task() const {
  auto it = attributes_.find("task");
  return it != attributes_.end() && it->is_string() ? it->get<std::string>() : "";
}

}  // namespace prism
