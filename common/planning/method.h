// Method: the one enum of planning methods, with the one string table that the
// CLI, the API and the results use.
//
//   bc           execute the prior's mean mu_p, no planning
//   dp           execute a chunk sampled from the diffusion policy (dp.safetensors), no planning
//   mppi         vanilla MPPI: init N(0, sigma_pi^2), mean-only updates
//   mppi_warm    warm-start MPPI: init N(mu_p, sigma_pi^2)
//   prism_mppi   PRISM: init by product-of-Gaussians fusion, sigma fixed
//   prism_cem    PoG init, then CEM refits mean and std each iteration
//   cem          vanilla CEM: init N(0, sigma_pi^2)
//   oracle_mppi  MPPI over the true simulator (an upper bound for mppi)
//   oracle_cem   CEM over the true simulator (an upper bound for cem)
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "common/util/status.h"

namespace prism {

enum class Method { kBc, kMppi, kMppiWarm, kPrismMppi, kPrismCem, kCem, kOracleMppi, kOracleCem, kDp };

// How the first iteration's sampling distribution is built (protocol.md section 1).
enum class InitMode { kNone, kWarmStart, kPog };

// Which update rule runs the J iterations.
enum class Optimizer { kNone, kMppi, kCem };

std::string_view MethodName(Method m);
StatusOr<Method> ParseMethod(std::string_view name);  // error lists the valid names
const std::vector<Method>& AllMethods();

InitMode MethodInitMode(Method m);
Optimizer MethodOptimizer(Method m);
bool MethodUsesPrior(Method m);       // bc, mppi_warm, prism_mppi, prism_cem
bool MethodUsesWorldModel(Method m);  // plans with the predictor: every planner except bc, dp and the oracles
bool MethodIsOracle(Method m);        // oracle_mppi, oracle_cem: plan over the true simulator, need no models
bool MethodUsesDiffusionPolicy(Method m);  // dp: needs dp.safetensors (and the world model's encoder)
bool MethodUsesSamples(Method m);     // K matters (all but bc and dp)
bool MethodUsesPriorScale(Method m);  // s matters: the prior's std is scaled (mppi_warm, prism_mppi, prism_cem)
std::string_view InitModeName(InitMode m);

}  // namespace prism
