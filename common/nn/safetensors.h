// Reading and writing .safetensors files (the Hugging Face format):
//   [8 bytes: little-endian u64 N][N bytes: JSON header][raw little-endian tensor bytes]
// The header maps tensor names to {"dtype", "shape", "data_offsets": [begin, end]}
// (offsets relative to the byte after the header) and may hold "__metadata__", a
// string -> string map. prism stores the model config, the action scaler and the
// provenance there as JSON strings.
//
// Every malformed input (truncated file, header over the size limit, bad JSON,
// offsets outside the data, byte count not matching the shape) is reported as a
// Status naming the file and, where relevant, the tensor. Nothing here throws.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/util/status.h"

namespace prism {

struct TensorInfo {
  std::string dtype;           // "F32", "F16", "I64", ...
  std::vector<int64_t> shape;  // PyTorch order, e.g. Linear weight is [out, in]
  size_t begin = 0;            // byte offsets into the data section
  size_t end = 0;
};

// Headers larger than this are refused (a corrupt length would otherwise ask for gigabytes).
constexpr uint64_t kMaxSafetensorsHeaderBytes = 64ull << 20;

class SafetensorsFile {
 public:
  static StatusOr<SafetensorsFile> Load(const std::string& path);
  static StatusOr<SafetensorsFile> Parse(std::string bytes, const std::string& source_name);

  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  const std::map<std::string, TensorInfo>& tensors() const { return tensors_; }
  const std::string& source() const { return source_; }

  // Copies tensor `name` into out[0..prod(shape)), checking that it exists, is F32
  // and has exactly `expected_shape`.
  Status ReadF32(const std::string& name, const std::vector<int64_t>& expected_shape, float* out) const;

 private:
  std::string source_;
  std::string bytes_;
  size_t data_start_ = 0;
  std::map<std::string, std::string> metadata_;
  std::map<std::string, TensorInfo> tensors_;
};

struct TensorToWrite {
  std::string name;
  std::vector<int64_t> shape;
  const float* data = nullptr;  // prod(shape) floats
};

// Writes F32 tensors and metadata. Writes to "<path>.tmp" and renames, so a
// crash never leaves a truncated file under the final name.
Status WriteSafetensors(const std::string& path, const std::vector<TensorToWrite>& tensors,
                        const std::map<std::string, std::string>& metadata);

// The same encoding into memory (used by tests that build malformed files).
std::string EncodeSafetensors(const std::vector<TensorToWrite>& tensors,
                              const std::map<std::string, std::string>& metadata);

std::string ShapeToString(const std::vector<int64_t>& shape);

}  // namespace prism
