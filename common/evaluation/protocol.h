// The evaluation protocol (protocol.md section 4, the LeWM / reference stack):
//   * start frames are drawn without replacement, seeded, from the rows of the pair set
//     whose step index is <= episode length - goal_offset - 1 (the pair set: the
//     evaluation set under protocol.pairs = "eval", the heldout default; the models'
//     training set under "train", the reference's; PairSetFile names it);
//   * the goal is the frame goal_offset (25) env steps later in the same episode;
//   * the env is reset, then set to the start frame's full simulator state (followed by
//     one physics substep under protocol.set_state_substep); the goal image is rendered
//     from the goal frame's state (the dataset's stored frame under stored_frames, which
//     also gives the first observation);
//   * budget 50 env steps; success is latched (the episode succeeds if the task's
//     success test holds after any step).
// Episode i of seed s always gets the same start and goal, so results are paired
// across methods (McNemar over matched episodes), and N episodes are a prefix of
// N + 1 episodes.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/contract/eval_protocol.h"
#include "common/dataset/episode_dataset.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "common/util/status.h"

namespace prism {

using contract::EvalProtocol;  // goal_offset, budget, mode and its switches (common/contract/eval_protocol.h)

// The planner settings `protocol` implies for `method`: cem_std_floor off for vanilla CEM when the
// protocol turns it off, observed_history = protocol.history, shift_warm_start for warm_start "shift".
PlannerConfig ProtocolPlanner(const EvalProtocol& protocol, Method method, PlannerConfig planner);

// The file name of the pair set for `task` under `protocol`: "<task>-eval.h5" or "<task>-train.h5"
// (the conventions of data/ and of a worker's --data-dir).
std::string PairSetFile(const std::string& task, const EvalProtocol& protocol);

struct StartGoal {
  int64_t start_row = 0;
  int64_t goal_row = 0;
  int64_t episode = 0;  // the dataset episode both rows belong to
};

// The first `count` start/goal pairs of seed `seed`.
StatusOr<std::vector<StartGoal>> ChooseStartGoals(const EpisodeDataset& data, const EvalProtocol& protocol,
                                                  uint64_t seed, int count);

}  // namespace prism
