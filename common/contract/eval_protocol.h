// EvalProtocol: the evaluation protocol's settings as they travel in a job (see
// common/evaluation/protocol.h for how start/goal pairs are chosen, and docs/protocols.md for
// what each switch does and which line of the reference stack it reproduces).
//
// Two named modes set the six switches together; each switch can also be set on its own (an
// ablation). `heldout` (the default) is this system's stricter evaluation; `reference` is the
// paper's stack (stable-worldmodel) as it runs:
//
//   switch             heldout                                reference
//   pairs              "eval": a separate evaluation set      "train": the models' training set
//   stored_frames      false: goal and first observation      true: the dataset's stored frames
//                      re-rendered from the simulator state
//   set_state_substep  false: setting a state is a copy       true: one physics substep after it
//                                                            (PushT's _set_state; Cube: no-op)
//   cem_std_floor      true: vanilla CEM's refit std >=       false: no floor on vanilla CEM's
//                      sigma_floor                            refit (the fused sigma keeps it)
//   history            0: the world model's full history      1: only z_t; the rollout grows the
//                      of real embeddings (3)                 context from predicted embeddings
//   warm_start         "reset": each plan call starts from    "shift": the unexecuted tail of the
//                      the method's initial distribution      last plan, zero-padded, is the next
//                                                            call's default mean (std reset)
//
// JSON: {"goal_offset", "budget", "mode", "pairs", "stored_frames", "set_state_substep",
// "cem_std_floor", "history", "warm_start"}, every field optional; "mode" applies its preset
// first, the other fields then override it ("custom" applies none). ToJson() writes goal_offset and budget only while
// every switch is at its heldout value (so payloads of the default protocol are unchanged), else
// every field, with "mode" = "heldout", "reference" or "custom" (derived from the switches).
// The oracles (oracle_mppi, oracle_cem) plan on the simulator: history and warm_start do not
// reach them, the others do.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::contract {

enum class PairSource { kEvalSet, kTrainSet };
enum class WarmStart { kReset, kShift };

struct EvalProtocol {
  int goal_offset = 25;  // env steps from the start frame to the goal frame, in [1, 10000]
  int budget = 50;       // env steps an episode may take, in [1, 100000]

  PairSource pairs = PairSource::kEvalSet;
  bool stored_frames = false;
  bool set_state_substep = false;
  bool cem_std_floor = true;
  // Real embeddings fed at plan time, in [0, 16]; 0 = all the world model takes (so does a value above it).
  int history = 0;
  WarmStart warm_start = WarmStart::kReset;

  static EvalProtocol Heldout() { return {}; }
  static EvalProtocol Reference();
  // "heldout", "reference", or nullopt for another name.
  static std::optional<EvalProtocol> Preset(const std::string& mode);

  // "heldout" or "reference" when every switch matches that preset, else "custom".
  std::string Mode() const;
  bool SwitchesEqual(const EvalProtocol& o) const;

  // One bad field of a protocol object: its name ("" when the value is not an object) and the message.
  struct FieldError {
    std::string field;
    std::string message;
  };
  // Applies the fields present in `j` on top of *this (see the header comment); unknown keys,
  // wrong types and out-of-range values are errors naming the field, *this unchanged then. Every
  // field is checked: the Status carries the first error, and `errors` (when given) receives all of
  // them (unknown keys in key order, then mode, pairs, warm_start, stored_frames, set_state_substep,
  // cem_std_floor, goal_offset, budget, history; cleared first), so a caller can report every bad field at once.
  Status ApplyJson(const nlohmann::json& j, std::vector<FieldError>* errors = nullptr);
  nlohmann::json ToJson() const;
};

const char* PairSourceName(PairSource p);  // "eval", "train"
const char* WarmStartName(WarmStart w);    // "reset", "shift"

}  // namespace prism::contract
