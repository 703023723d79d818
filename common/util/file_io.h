// Small file helpers shared by the command-line tools and trainers: read a JSON document, write a file so that a
// crash never leaves a half-written one under the final name (write <path>.tmp, then rename), append
// one line, read a token file. Errors name the path.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism {

StatusOr<nlohmann::json> ReadJsonFile(const std::string& path);
// Creates the missing parent folders of `path`.
Status MakeParents(const std::string& path);
// Creates missing parent directories.
Status WriteFileAtomic(const std::string& path, const std::string& text);
Status AppendToFile(const std::string& path, const std::string& text);
// The first line of `path` (a secret token file); empty path: the environment variable `env`, or "".
std::string ReadTokenFile(const std::string& path, const char* env);

}  // namespace prism
