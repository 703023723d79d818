#include "common/nn/model_io.h"

#include <set>

namespace prism {

Status LoadParams(const SafetensorsFile& file, const std::vector<ParamRef>& params) {
  std::set<std::string> known;
  for (const ParamRef& p : params) {
    PRISM_RETURN_IF_ERROR(file.ReadF32(p.name, p.shape, p.data));
    known.insert(p.name);
  }
  for (const auto& [name, info] : file.tensors())
    if (!known.count(name))
      return InvalidArgument("safetensors '" + file.source() + "': unexpected tensor '" + name +
                             "' (not a parameter of this model; wrong file or config?)");
  return Status::Ok();
}

Status SaveParams(const std::string& path, const std::vector<ParamRef>& params,
                  const std::map<std::string, std::string>& metadata) {
  std::vector<TensorToWrite> tensors;
  tensors.reserve(params.size());
  for (const ParamRef& p : params) tensors.push_back({p.name, p.shape, p.data});
  return WriteSafetensors(path, tensors, metadata);
}

StatusOr<nlohmann::json> MetadataJson(const SafetensorsFile& file, const std::string& key) {
  auto it = file.metadata().find(key);
  if (it == file.metadata().end())
    return InvalidArgument("safetensors '" + file.source() + "': __metadata__ has no '" + key + "' entry");
  nlohmann::json j = nlohmann::json::parse(it->second, nullptr, false);
  if (j.is_discarded())
    return InvalidArgument("safetensors '" + file.source() + "': __metadata__['" + key + "'] is not valid JSON");
  return j;
}

int64_t CountParams(const std::vector<ParamRef>& params) {
  int64_t n = 0;
  for (const ParamRef& p : params)
    if (p.name.find("running_") == std::string::npos) n += p.size;
  return n;
}

Status JsonInt(const nlohmann::json& j, const std::string& key, int* out, int min_value) {
  if (!j.contains(key)) return Status::Ok();  // keep the default
  if (!j[key].is_number_integer()) return InvalidArgument("config '" + key + "' must be an integer");
  const int64_t v = j[key].get<int64_t>();
  if (v < min_value || v > (1 << 20))
    return InvalidArgument("config '" + key + "' = " + std::to_string(v) + " out of range [" +
                           std::to_string(min_value) + ", 1048576]");
  *out = static_cast<int>(v);
  return Status::Ok();
}

Status JsonIntList(const nlohmann::json& j, const std::string& key, std::vector<int>* out) {
  if (!j.contains(key)) return Status::Ok();
  if (!j[key].is_array() || j[key].empty()) return InvalidArgument("config '" + key + "' must be a non-empty array");
  std::vector<int> v;
  for (const auto& e : j[key]) {
    if (!e.is_number_integer() || e.get<int64_t>() < 1 || e.get<int64_t>() > 4096)
      return InvalidArgument("config '" + key + "' entries must be integers in [1, 4096]");
    v.push_back(e.get<int>());
  }
  *out = v;
  return Status::Ok();
}

Status JsonString(const nlohmann::json& j, const std::string& key, std::string* out) {
  if (!j.contains(key)) return Status::Ok();
  if (!j[key].is_string()) return InvalidArgument("config '" + key + "' must be a string");
  *out = j[key].get<std::string>();
  return Status::Ok();
}

}  // namespace prism
