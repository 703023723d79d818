// The --method and --planner flags that prism eval, prism probe and prism bench plan share, and the
// --protocol flag of prism eval, probe, planner-data and reproduce.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/contract/eval_protocol.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "common/util/status.h"

namespace prism::cli {

// Applies the JSON object in `text` (empty: no overrides) to *config; the error names the flag and the problem.
Status ApplyPlannerFlag(const std::string& text, PlannerConfig* config);

// Parses a flag whose value is a JSON object (e.g. --task-options); the error names the flag.
StatusOr<nlohmann::json> ParseJsonArg(const std::string& flag, const std::string& text);

// Parses --method into *method and applies --planner to *config.
Status ParseMethodAndPlanner(const std::string& method_name, const std::string& planner_json, Method* method,
                             PlannerConfig* config);

// Parses --protocol: a mode name ("heldout", "reference") becomes {"mode": name}, a JSON object of protocol fields
// (common/contract/eval_protocol.h, e.g. '{"mode": "heldout", "history": 1}') is returned as it is, after checking
// that it applies to a heldout protocol; empty text gives {}. The error names the flag and the problem.
StatusOr<nlohmann::json> ParseProtocolFlag(const std::string& text);

// Applies --protocol (ParseProtocolFlag's object) to *protocol; empty: nothing changes.
Status ApplyProtocolFlag(const std::string& text, contract::EvalProtocol* protocol);
constexpr const char* kProtocolFlagHelp =
    "evaluation protocol: heldout (default) or reference (the paper's stack), or JSON switches, e.g. "
    "'{\"mode\": \"heldout\", \"history\": 1}' (docs/protocols.md)";

}  // namespace prism::cli
