#include "common/contract/episode_record.h"

#include "common/contract/field_reader.h"

namespace prism::contract {

using nlohmann::json;

namespace {
constexpr int64_t kMaxCount = 1000000000;  // bounds episode indices, steps and plan calls
}  // namespace

json EpisodeRecord::ToJson() const {
  return {{"episode", episode},
          {"start_row", start_row},
          {"goal_row", goal_row},
          {"success", success},
          {"steps_to_success", steps_to_success < 0 ? json(nullptr) : json(steps_to_success)},
          {"steps", steps},
          {"final_distance", final_distance},
          {"plan_calls", plan_calls},
          {"ms_per_plan", ms_per_plan},
          {"prior_ms_per_plan", prior_ms_per_plan}};
}

StatusOr<EpisodeRecord> EpisodeRecord::FromJson(const json& j, const std::string& where) {
  FieldReader r(j, where);
  EpisodeRecord e;
  e.episode = static_cast<int>(r.Int("episode", 0, kMaxCount));
  e.start_row = r.OptionalInt("start_row", -1, INT64_MAX).value_or(-1);
  e.goal_row = r.OptionalInt("goal_row", -1, INT64_MAX).value_or(-1);
  e.success = r.Bool("success");
  e.steps_to_success = static_cast<int>(r.OptionalInt("steps_to_success", 0, kMaxCount).value_or(-1));
  e.steps = static_cast<int>(r.Int("steps", 0, kMaxCount));
  e.final_distance = r.Number("final_distance", -1e300, 1e300);
  e.plan_calls = static_cast<int>(r.Int("plan_calls", 0, kMaxCount));
  e.ms_per_plan = r.Number("ms_per_plan", 0, 1e300);
  e.prior_ms_per_plan = r.OptionalNumber("prior_ms_per_plan", 0, 1e300).value_or(0);
  PRISM_RETURN_IF_ERROR(r.status());
  if (!e.success && e.steps_to_success >= 0)
    return InvalidArgument(where + ": success is false but steps_to_success is " + std::to_string(e.steps_to_success) +
                           " (null unless the episode succeeded)");
  if (e.steps_to_success > e.steps)
    return InvalidArgument(where + ": steps_to_success " + std::to_string(e.steps_to_success) + " exceeds steps " +
                           std::to_string(e.steps));
  return e;
}

}  // namespace prism::contract
