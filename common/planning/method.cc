#include "common/planning/method.h"

#include <array>
#include <utility>

namespace prism {
namespace {

constexpr std::array<std::pair<Method, std::string_view>, 9> kNames = {{
    {Method::kBc, "bc"},
    {Method::kMppi, "mppi"},
    {Method::kMppiWarm, "mppi_warm"},
    {Method::kPrismMppi, "prism_mppi"},
    {Method::kPrismCem, "prism_cem"},
    {Method::kCem, "cem"},
    {Method::kOracleMppi, "oracle_mppi"},
    {Method::kOracleCem, "oracle_cem"},
    {Method::kDp, "dp"},
}};

}  // namespace

std::string_view MethodName(Method m) {
  for (const auto& [method, name] : kNames)
    if (method == m) return name;
  return "unknown";
}

StatusOr<Method> ParseMethod(std::string_view name) {
  for (const auto& [method, n] : kNames)
    if (n == name) return method;
  std::string valid;
  for (const auto& [method, n] : kNames) valid += (valid.empty() ? "" : ", ") + std::string(n);
  return InvalidArgument("unknown method '" + std::string(name) + "' (valid: " + valid + ")");
}

const std::vector<Method>& AllMethods() {
  static const std::vector<Method> all = [] {
    std::vector<Method> v;
    for (const auto& [m, n] : kNames) v.push_back(m);
    return v;
  }();
  return all;
}

InitMode MethodInitMode(Method m) {
  switch (m) {
    case Method::kMppiWarm: return InitMode::kWarmStart;
    case Method::kPrismMppi:
    case Method::kPrismCem: return InitMode::kPog;
    default: return InitMode::kNone;
  }
}

Optimizer MethodOptimizer(Method m) {
  switch (m) {
    case Method::kBc:
    case Method::kDp: return Optimizer::kNone;
    case Method::kPrismCem:
    case Method::kCem:
    case Method::kOracleCem: return Optimizer::kCem;
    default: return Optimizer::kMppi;
  }
}

bool MethodUsesPrior(Method m) {
  return m == Method::kBc || m == Method::kMppiWarm || m == Method::kPrismMppi || m == Method::kPrismCem;
}
bool MethodUsesWorldModel(Method m) { return m != Method::kBc && m != Method::kDp && !MethodIsOracle(m); }
bool MethodIsOracle(Method m) { return m == Method::kOracleMppi || m == Method::kOracleCem; }
bool MethodUsesDiffusionPolicy(Method m) { return m == Method::kDp; }
bool MethodUsesSamples(Method m) { return m != Method::kBc && m != Method::kDp; }

bool MethodUsesPriorScale(Method m) { return MethodUsesPrior(m) && m != Method::kBc; }

std::string_view InitModeName(InitMode m) {
  switch (m) {
    case InitMode::kNone: return "none";
    case InitMode::kWarmStart: return "warm_start";
    case InitMode::kPog: return "pog";
  }
  return "unknown";
}

}  // namespace prism
