// EvalProtocol: the evaluation protocol's settings as they travel in a job (see
// common/evaluation/protocol.h for what they mean and how start/goal pairs are chosen).
#pragma once

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::contract {

struct EvalProtocol {
  int goal_offset = 25;  // env steps from the start frame to the goal frame
  int budget = 50;       // env steps an episode may take

  // Applies the fields present in `j` ({"goal_offset": .., "budget": ..}, each an integer in
  // [1, 100000]) on top of *this; unknown keys and wrong types are errors, *this unchanged then.
  Status ApplyJson(const nlohmann::json& j);
  nlohmann::json ToJson() const { return {{"goal_offset", goal_offset}, {"budget", budget}}; }
};

}  // namespace prism::contract
