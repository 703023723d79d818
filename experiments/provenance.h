// What a report says about where its numbers came from: the models' content digest, the time,
// the machine. Sweep names carry the digest and the commit, so stored results are reused only for
// the same models and the same code.
#pragma once

#include <string>

namespace prism::experiments {

// FNV-1a 64 of wm.safetensors, prior.safetensors and dp.safetensors in `dir` (those present), as 12 hex
// digits; "absent" when none exists.
std::string ModelDigest(const std::string& dir);

// FNV-1a 64 of the running executable (/proc/self/exe), 12 hex digits: names the code that runs the
// episodes in embedded mode (rebuilt code => a new digest, whatever the configure-time commit says).
std::string ExecutableDigest();

std::string UtcNow();              // "2026-12-14T19:30:00Z"
std::string MachineDescription();  // "2 cores, Intel(R) Xeon(R) ..., Linux 6.1"

}  // namespace prism::experiments
