#include "experiments/provenance.h"

#include <sys/utsname.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>

namespace prism::experiments {

std::string ModelDigest(const std::string& dir) {
  uint64_t h = 1469598103934665603ull;
  bool any = false;
  for (const char* f : {"/wm.safetensors", "/prior.safetensors"}) {
    std::ifstream in(dir + f, std::ios::binary);
    if (!in) continue;
    any = true;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
      for (std::streamsize i = 0; i < in.gcount(); ++i) {
        h ^= static_cast<unsigned char>(buf[i]);
        h *= 1099511628211ull;
      }
    }
  }
  if (!any) return "absent";
  char out[32];
  std::snprintf(out, sizeof out, "%012llx", static_cast<unsigned long long>(h & 0xffffffffffffull));
  return out;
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
