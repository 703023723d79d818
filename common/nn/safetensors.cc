#include "common/nn/safetensors.h"

#include <bit>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

static_assert(std::endian::native == std::endian::little, "safetensors I/O assumes a little-endian host");

namespace prism {
namespace {

size_t DtypeBytes(const std::string& dtype) {
  if (dtype == "F64" || dtype == "I64" || dtype == "U64") return 8;
  if (dtype == "F32" || dtype == "I32" || dtype == "U32") return 4;
  if (dtype == "F16" || dtype == "BF16" || dtype == "I16" || dtype == "U16") return 2;
  if (dtype == "I8" || dtype == "U8" || dtype == "BOOL" || dtype == "F8_E4M3" || dtype == "F8_E5M2") return 1;
  return 0;
}

}  // namespace

std::string ShapeToString(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

StatusOr<SafetensorsFile> SafetensorsFile::Load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFound("cannot open safetensors file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return DataLoss("error reading '" + path + "'");
  return Parse(ss.str(), path);
}

StatusOr<SafetensorsFile> SafetensorsFile::Parse(std::string bytes, const std::string& source) {
  auto fail = [&source](const std::string& what) { return DataLoss("safetensors '" + source + "': " + what); };
  if (bytes.size() < 8) return fail("file is " + std::to_string(bytes.size()) + " bytes, shorter than the 8-byte header length");
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  if (n > kMaxSafetensorsHeaderBytes)
    return fail("header length " + std::to_string(n) + " exceeds the limit of " +
                std::to_string(kMaxSafetensorsHeaderBytes) + " bytes (corrupt or not a safetensors file)");
  if (8 + n > bytes.size())
    return fail("header length " + std::to_string(n) + " runs past the end of the file (" +
                std::to_string(bytes.size()) + " bytes): truncated");
  nlohmann::json header = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<long>(n),
                                                nullptr, /*allow_exceptions=*/false);
  if (header.is_discarded()) return fail("header is not valid JSON");
  if (!header.is_object()) return fail("header must be a JSON object");

  SafetensorsFile f;
  f.source_ = source;
  f.data_start_ = 8 + n;
  const size_t data_size = bytes.size() - f.data_start_;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object()) return fail("__metadata__ must be an object of strings");
      for (const auto& [k, v] : entry.items()) {
        if (!v.is_string()) return fail("__metadata__['" + k + "'] must be a string");
        f.metadata_[k] = v.get<std::string>();
      }
      continue;
    }
    auto tfail = [&](const std::string& what) { return fail("tensor '" + name + "': " + what); };
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets"))
      return tfail("entry must have dtype, shape and data_offsets");
    if (!entry["dtype"].is_string()) return tfail("dtype must be a string");
    TensorInfo t;
    t.dtype = entry["dtype"].get<std::string>();
    const size_t elem = DtypeBytes(t.dtype);
    if (elem == 0) return tfail("unknown dtype '" + t.dtype + "'");
    if (!entry["shape"].is_array()) return tfail("shape must be an array");
    uint64_t count = 1;
    for (const auto& d : entry["shape"]) {
      if (!d.is_number_unsigned() && !(d.is_number_integer() && d.get<int64_t>() >= 0))
        return tfail("shape entries must be non-negative integers, got " + entry["shape"].dump());
      const uint64_t dim = d.get<uint64_t>();
      if (dim != 0 && count > (UINT64_MAX / dim)) return tfail("shape overflows");
      count *= dim;
      t.shape.push_back(static_cast<int64_t>(dim));
    }
    const auto& off = entry["data_offsets"];
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      return tfail("data_offsets must be [begin, end] with non-negative integers");
    t.begin = off[0].get<uint64_t>();
    t.end = off[1].get<uint64_t>();
    if (t.begin > t.end || t.end > data_size)
      return tfail("data_offsets [" + std::to_string(t.begin) + ", " + std::to_string(t.end) +
                   "] outside the data section of " + std::to_string(data_size) + " bytes (truncated file?)");
    if (count > (UINT64_MAX / elem) || t.end - t.begin != count * elem)
      return tfail("holds " + std::to_string(t.end - t.begin) + " bytes, but " + t.dtype + " " +
                   ShapeToString(t.shape) + " needs " + std::to_string(count * elem));
    f.tensors_.emplace(name, std::move(t));
  }
  f.bytes_ = std::move(bytes);
  return f;
}

Status SafetensorsFile::ReadF32(const std::string& name, const std::vector<int64_t>& expected_shape,
                                float* out) const {
  auto it = tensors_.find(name);
  if (it == tensors_.end())
    return NotFound("safetensors '" + source_ + "': missing tensor '" + name + "' (expected F32 " +
                    ShapeToString(expected_shape) + ")");
  const TensorInfo& t = it->second;
  if (t.dtype != "F32")
    return InvalidArgument("safetensors '" + source_ + "': tensor '" + name + "' has dtype " + t.dtype +
                           ", expected F32 (export with tensor.float())");
  if (t.shape != expected_shape)
    return InvalidArgument("safetensors '" + source_ + "': tensor '" + name + "' has shape " +
                           ShapeToString(t.shape) + ", expected " + ShapeToString(expected_shape) +
                           " (does the model config match the weights?)");
  std::memcpy(out, bytes_.data() + data_start_ + t.begin, t.end - t.begin);
  return Status::Ok();
}

std::string EncodeSafetensors(const std::vector<TensorToWrite>& tensors,
                              const std::map<std::string, std::string>& metadata) {
  nlohmann::json header = nlohmann::json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  size_t offset = 0;
  for (const auto& t : tensors) {
    int64_t count = 1;
    for (int64_t d : t.shape) count *= d;
    const size_t nbytes = static_cast<size_t>(count) * sizeof(float);
    header[t.name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + nbytes}}};
    offset += nbytes;
  }
  std::string h = header.dump();
  while ((8 + h.size()) % 8 != 0) h.push_back(' ');  // the format allows trailing spaces; aligns the data
  std::string out(8, '\0');
  const uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  out += h;
  out.reserve(out.size() + offset);
  for (const auto& t : tensors) {
    int64_t count = 1;
    for (int64_t d : t.shape) count *= d;
    out.append(reinterpret_cast<const char*>(t.data), static_cast<size_t>(count) * sizeof(float));
  }
  return out;
}

Status WriteSafetensors(const std::string& path, const std::vector<TensorToWrite>& tensors,
                        const std::map<std::string, std::string>& metadata) {
  const std::string bytes = EncodeSafetensors(tensors, metadata);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return NotFound("cannot create '" + tmp + "'");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) return DataLoss("error writing '" + tmp + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return DataLoss("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  return Status::Ok();
}

}  // namespace prism
