// Model references on the wire: a sweep names a model set, it never passes a path.
//
// A model set is a folder of weight files, <models_dir>/<name>/ on every worker: wm.safetensors
// (the world model) and, for methods with a prior, prior.safetensors. A sweep refers to it as
//
//   "models": {"pusht": "pusht-v2"}                                   a name, or
//   "models": {"pusht": {"name": "pusht-v2", "sha256": "<64 hex>"}}   a name pinned by digest.
//
// Names match [A-Za-z0-9._-]{1,100} and are neither "." nor "..": no path separators, no parent
// references, no absolute paths, so a sweep can only reach folders inside the worker's --models-dir.
// Without an entry a task uses the set named after the task (<models_dir>/pusht, the shipped layout).
//
// The set digest is SHA-256 over the set's manifest, the text `sha256sum` prints for the weight files
// present in the folder, in name order ("<hex>  prior.safetensors\n<hex>  wm.safetensors\n"), so a
// person computes it with
//
//   (cd models/pusht && sha256sum prior.safetensors wm.safetensors | sha256sum)
//
// (or `prism models-digest models/pusht`). A worker computes the digests of the files it loads,
// refuses a job whose pin differs (the job fails with both digests in its error), and reports them
// with every completed job, so results can say which weights each cell ran on.
#pragma once

#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::contract {

// The weight files a model set may hold, in manifest (name) order.
inline constexpr const char* kModelSetFiles[] = {"dp.safetensors", "prior.safetensors", "wm.safetensors"};

struct ModelRef {
  std::string name;
  std::optional<std::string> sha256;  // the set digest (lowercase hex, 64 digits) the weights must have

  // A bare name when unpinned, else {"name", "sha256"}.
  nlohmann::json ToJson() const;
  // Accepts a string (a name) or {"name": string, "sha256"?: string} (read through FieldReader); errors name
  // the field from "models" on ("models.sha256 must be ...", "models has an unknown field ..."), so a caller
  // prefixes its own path ("job." + message).
  static StatusOr<ModelRef> FromJson(const nlohmann::json& j);
};

// OK when `name` is a valid model-set name (see above); else InvalidArgument saying why.
Status ValidateModelSetName(const std::string& name);
// OK when `hex` is 64 lowercase hexadecimal digits.
Status ValidateSha256(const std::string& hex);

// The digests of a model set's files as loaded.
struct ModelSetDigest {
  std::map<std::string, std::string> files;  // file name -> SHA-256 (hex), the files present
  std::string sha256;                        // the set digest over `files` (the manifest above)
  nlohmann::json ToJson() const;             // {"sha256": set, "files": {name: hex}}
  static StatusOr<ModelSetDigest> FromJson(const nlohmann::json& j);
};

// SHA-256 of one file's bytes, as 64 lowercase hex digits.
StatusOr<std::string> Sha256File(const std::string& path);
// Digests the weight files present in `dir` (NotFound when it holds none of them).
StatusOr<ModelSetDigest> DigestModelSet(const std::string& dir);

}  // namespace prism::contract
