#include "common/evaluation/protocol.h"

#include <numeric>

#include "common/util/random.h"

namespace prism {

PlannerConfig ProtocolPlanner(const EvalProtocol& protocol, Method method, PlannerConfig planner) {
  if (method == Method::kCem) planner.cem_std_floor = protocol.cem_std_floor;
  planner.observed_history = protocol.history;
  planner.shift_warm_start = protocol.warm_start == contract::WarmStart::kShift;
  return planner;
}

std::string PairSetFile(const std::string& task, const EvalProtocol& protocol) {
  return task + (protocol.pairs == contract::PairSource::kTrainSet ? "-train.h5" : "-eval.h5");
}

StatusOr<std::vector<StartGoal>> ChooseStartGoals(const EpisodeDataset& data, const EvalProtocol& protocol,
                                                  uint64_t seed, int count) {
  std::vector<StartGoal> eligible;
  for (int64_t e = 0; e < data.episodes(); ++e) {
    const int64_t off = data.ep_offset()[e], len = data.ep_len()[e];
    for (int64_t step = 0; step <= len - protocol.goal_offset - 1; ++step)
      eligible.push_back({off + step, off + step + protocol.goal_offset, e});
  }
  if (count < 0 || static_cast<size_t>(count) > eligible.size())
    return InvalidArgument("evaluation set '" + data.path() + "' has " + std::to_string(eligible.size()) +
                           " eligible start frames (goal_offset " + std::to_string(protocol.goal_offset) +
                           "), fewer than the " + std::to_string(count) + " episodes asked for");
  // A seeded partial Fisher-Yates shuffle: the first `count` of a full permutation.
  const uint64_t key = DeriveKey({seed, 0x5EED});
  std::vector<StartGoal> chosen;
  for (int i = 0; i < count; ++i) {
    const uint64_t n = eligible.size() - static_cast<uint64_t>(i);
    const uint64_t j = static_cast<uint64_t>(i) + CounterBits(key, static_cast<uint64_t>(i)) % n;
    std::swap(eligible[i], eligible[j]);
    chosen.push_back(eligible[i]);
  }
  return chosen;
}

}  // namespace prism
