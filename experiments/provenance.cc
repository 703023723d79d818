#include "experiments/provenance.h"

#include <sys/utsname.h>

#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>
#include <vector>

#include "common/util/file_io.h"

namespace prism::experiments {

std::string ModelDigest(const std::string& dir) {
  uint64_t h = kFnvOffset;
  bool any = false;
  for (const char* f : {"/wm.safetensors", "/prior.safetensors", "/dp.safetensors"}) any |= HashFile(dir + f, &h);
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
