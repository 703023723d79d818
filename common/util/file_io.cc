#include "common/util/file_io.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace prism {

uint64_t FnvFold(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

bool HashFile(const std::string& path, uint64_t* h) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::vector<char> buf(1 << 16);
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0)
    *h = FnvFold(*h, buf.data(), static_cast<size_t>(in.gcount()));
  return true;
}

std::string Hex12(uint64_t h) {
  char out[32];
  std::snprintf(out, sizeof out, "%012llx", static_cast<unsigned long long>(h & 0xffffffffffffull));
  return out;
}

StatusOr<std::string> FileDigest(const std::string& path) {
  uint64_t h = kFnvOffset;
  if (!HashFile(path, &h)) return NotFound("cannot open '" + path + "' to hash it");
  return Hex12(h);
}

Status MakeParents(const std::string& path) {
  std::error_code ec;
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) return FailedPrecondition("cannot create the folder '" + parent.string() + "': " + ec.message());
  return Status::Ok();
}

StatusOr<nlohmann::json> ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFound("cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(ss.str(), nullptr, false);
  if (j.is_discarded()) return InvalidArgument("'" + path + "' is not valid JSON");
  return j;
}

Status WriteFileAtomic(const std::string& path, const std::string& text) {
  PRISM_RETURN_IF_ERROR(MakeParents(path));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) return FailedPrecondition("cannot write '" + tmp + "'");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return FailedPrecondition("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  return Status::Ok();
}

Status AppendToFile(const std::string& path, const std::string& text) {
  PRISM_RETURN_IF_ERROR(MakeParents(path));
  std::ofstream out(path, std::ios::app);
  out << text;
  return out ? Status::Ok() : FailedPrecondition("cannot append to '" + path + "'");
}

std::string ReadTokenFile(const std::string& path, const char* env) {
  if (path.empty()) {
    const char* e = std::getenv(env);
    return e ? e : "";
  }
  std::ifstream in(path);
  std::string t;
  std::getline(in, t);
  return t;
}

}  // namespace prism
