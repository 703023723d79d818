#include "experiments/provenance.h"

#include <sys/utsname.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>
#include <vector>

namespace prism::experiments {

namespace {

// Folds a file into an FNV-1a 64 hash; false when it cannot be opened.
bool HashFile(const std::string& path, uint64_t* h) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::vector<char> buf(1 << 16);
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      *h ^= static_cast<unsigned char>(buf[static_cast<size_t>(i)]);
      *h *= 1099511628211ull;
    }
  }
  return true;
}

std::string Hex12(uint64_t h) {
  char out[32];
  std::snprintf(out, sizeof out, "%012llx", static_cast<unsigned long long>(h & 0xffffffffffffull));
  return out;
}

constexpr uint64_t kFnvOffset = 1469598103934665603ull;

}  // namespace

std::string ModelDigest(const std::string& dir) {
  uint64_t h = kFnvOffset;
  bool any = false;
  for (const char* f : {"/wm.safetensors", "/prior.safetensors"}) any |= HashFile(dir + f, &h);
  return any ? Hex12(h) : "absent";
}

std::string ExecutableDigest() {
  uint64_t h = kFnvOffset;
  return HashFile("/proc/self/exe", &h) ? Hex12(h) : "unknown";
}

std::string UtcNow() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string MachineDescription() {
  std::string model;
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  utsname u{};
  uname(&u);
  return std::to_string(std::thread::hardware_concurrency()) + " cores, " + (model.empty() ? "unknown CPU" : model) + ", " +
         u.sysname + " " + u.release;
}

}  // namespace prism::experiments
