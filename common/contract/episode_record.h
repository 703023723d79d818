// One evaluated episode, as a worker reports it and the server stores it.
//
// The same struct is written by the episode runner (common/evaluation), sent by workers in
// POST /v1/jobs/{id}/complete, parsed and stored by the server, and read back by the reports; its one
// parser is FromJson, which names the first bad field and never throws.
//
// Wire form (docs/api.md, "episode record"):
//   {"episode": 3, "start_row": 812, "goal_row": 837, "success": true, "steps_to_success": 31,
//    "steps": 50, "final_distance": 4.2, "plan_calls": 2, "ms_per_plan": 11.5, "prior_ms_per_plan": 0.04}
// steps_to_success is null when the episode never succeeded (and may be omitted by a worker that does not
// track it); a failed episode with a steps_to_success, or one larger than steps, is an error; ms_per_plan and prior_ms_per_plan are
// means over the episode's plan calls (0 when it made none). start_row and goal_row are optional on
// input (older workers did not send them) and default to -1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::contract {

struct EpisodeRecord {
  int episode = 0;          // index within the seed's episode list
  int64_t start_row = -1;   // evaluation-set rows of the start and goal frames
  int64_t goal_row = -1;
  bool success = false;
  int steps_to_success = -1;  // env steps until the first success, -1 if none
  int steps = 0;              // env steps executed
  double final_distance = 0;  // Task::Distance to the goal at the end
  int plan_calls = 0;
  double ms_per_plan = 0;        // mean time inside Policy::Act per plan call
  double prior_ms_per_plan = 0;  // of which the prior head
  // A diagnostic of the episode runner, not part of the wire form (ToJson omits it, FromJson leaves it empty):
  // Task::Distance to the goal just before each plan call, then once at the end (plan_calls + 1 entries).
  // `prism eval --trace-distance` prints it; it shows where in the closed loop an episode stalls.
  std::vector<double> distance_at_plan;

  nlohmann::json ToJson() const;
  // `where` prefixes error messages ("records[3]"). Unknown fields are ignored (newer workers may add some).
  static StatusOr<EpisodeRecord> FromJson(const nlohmann::json& j, const std::string& where = "record");
};

}  // namespace prism::contract
