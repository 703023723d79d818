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
// FNV-1a 64: FnvFold folds n bytes into h and returns it; HashFile folds one file into *h (false if it cannot be
// opened); FileDigest is one file's hash as 12 hex digits (a content id, not a security hash).
constexpr uint64_t kFnvOffset = 1469598103934665603ull;
uint64_t FnvFold(uint64_t h, const void* data, size_t n);
bool HashFile(const std::string& path, uint64_t* h);
std::string Hex12(uint64_t h);
StatusOr<std::string> FileDigest(const std::string& path);

// The first line of `path` (a secret token file); empty path: the environment variable `env`, or "".
std::string ReadTokenFile(const std::string& path, const char* env);

}  // namespace prism
