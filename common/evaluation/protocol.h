// The evaluation protocol (protocol.md section 4, the LeWM / reference stack):
//   * start frames are drawn without replacement, seeded, from evaluation-set rows
//     whose step index is <= episode length - goal_offset - 1;
//   * the goal is the frame goal_offset (25) env steps later in the same episode;
//   * the env is reset, then set to the start frame's full simulator state; the goal
//     image is rendered from the goal frame's state;
//   * budget 50 env steps; success is latched (the episode succeeds if the task's
//     success test holds after any step).
// Episode i of seed s always gets the same start and goal, so results are paired
// across methods (McNemar over matched episodes), and N episodes are a prefix of
// N + 1 episodes.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "common/contract/eval_protocol.h"
#include "common/dataset/episode_dataset.h"
#include "common/util/status.h"

namespace prism {

using contract::EvalProtocol;  // goal_offset, budget (common/contract/eval_protocol.h)

struct StartGoal {
  int64_t start_row = 0;
  int64_t goal_row = 0;
  int64_t episode = 0;  // the dataset episode both rows belong to
};

// The first `count` start/goal pairs of seed `seed`.
StatusOr<std::vector<StartGoal>> ChooseStartGoals(const EpisodeDataset& data, const EvalProtocol& protocol,
                                                  uint64_t seed, int count);

}  // namespace prism
