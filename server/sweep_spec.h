// Sweep specifications: validation and grid expansion.
//
// A sweep spec is the body of POST /v1/sweeps; its contract is
// schemas/sweep.schema.json, and ValidateAndPlan() checks exactly those rules
// in code (Debian 12 ships no C++ JSON-Schema validator). It collects every
// problem found, each with a JSON pointer into the spec, so a person can fix
// them all in one go.
//
// Expansion: the cells are task x method x K x s, with meaningless axes
// dropped by the contract's axis rule (contract::AxesOf: bc ignores K and s;
// methods without a prior scale ignore s) and the duplicates this creates removed.
// A "models" entry per task is a model-set name or {"name", "sha256"}
// (common/contract/model_ref.h), never a path. Each cell runs every seed; each seed's
// `episodes` episodes are split into jobs of `batch` episodes. Job (cell,
// seed, first_episode) always runs the same episodes (EvalOptions.seed = seed,
// first_episode = the batch start), whoever runs it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/contract/job_spec.h"
#include "common/util/status.h"

namespace prism::server {

struct FieldError {
  std::string pointer;  // JSON pointer into the spec, e.g. "/grid/K/1"
  std::string message;
  nlohmann::json ToJson() const { return {{"pointer", pointer}, {"detail", message}}; }
};

struct SweepLimits {
  int64_t max_jobs = 10000;     // a grid expanding to more jobs is refused (--max-jobs)
  int default_batch = 25;       // episodes per job when the spec has no "batch" (--batch)
  int default_max_attempts = 3;  // claims per job when the spec has no "max_attempts"
};


struct SweepPlan {
  std::string name;
  std::string canonical_spec;  // the spec re-serialised with sorted keys (identity for resubmission)
  int cells = 0;
  int64_t episodes_total = 0;
  int max_attempts = 3;
  std::vector<contract::JobSpec> jobs;  // stored as JobSpec::ToJson(), the payload a worker receives
};

// The task and method names the schema allows (its enums): contract::TaskNames() and MethodNames().

// Validates `spec` and expands its grid. On any problem returns InvalidArgument
// (message: the first problem) and appends every problem to *errors.
StatusOr<SweepPlan> ValidateAndPlan(const nlohmann::json& spec, const SweepLimits& limits,
                                    std::vector<FieldError>* errors);

}  // namespace prism::server
