// The arithmetic precision of the world-model rollout's GEMMs (common/nn/small_gemm.h), a planner
// setting ("precision" in planner JSON; common/planning/planner_config.h). fp32 is the default and
// the parity reference; bf16 rounds the GEMM inputs to bfloat16 and accumulates in float.
#pragma once

#include <string>

namespace prism {

enum class Precision { kFp32, kBf16 };

inline const char* PrecisionName(Precision p) { return p == Precision::kBf16 ? "bf16" : "fp32"; }

// "fp32" | "bf16"; false on anything else.
inline bool ParsePrecision(const std::string& name, Precision* out) {
  if (name == "fp32") *out = Precision::kFp32;
  else if (name == "bf16") *out = Precision::kBf16;
  else return false;
  return true;
}

}  // namespace prism
