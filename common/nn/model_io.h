// Moving a model's named parameters in and out of safetensors files.
//
// Loading is strict, like PyTorch's load_state_dict(strict=True): every parameter
// must be present with dtype F32 and its exact shape, and a tensor the model does
// not know is an error too (it usually means the wrong file or config).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/nn/layers.h"
#include "common/nn/safetensors.h"

namespace prism {

Status LoadParams(const SafetensorsFile& file, const std::vector<ParamRef>& params);
Status SaveParams(const std::string& path, const std::vector<ParamRef>& params,
                  const std::map<std::string, std::string>& metadata);

// Parses metadata[key] as JSON, with an error naming the file and the key.
StatusOr<nlohmann::json> MetadataJson(const SafetensorsFile& file, const std::string& key);

int64_t CountParams(const std::vector<ParamRef>& params);

// Small helpers for reading model configs from JSON with errors that name the field.
Status JsonInt(const nlohmann::json& j, const std::string& key, int* out, int min_value = 1);
Status JsonIntList(const nlohmann::json& j, const std::string& key, std::vector<int>* out);
Status JsonString(const nlohmann::json& j, const std::string& key, std::string* out);

}  // namespace prism
