#include "common/contract/eval_protocol.h"

#include "common/contract/field_reader.h"

namespace prism::contract {

Status EvalProtocol::ApplyJson(const nlohmann::json& j) {
  if (!j.is_object()) return InvalidArgument("protocol must be a JSON object, got " + DescribeJson(j));
  for (const auto& [k, v] : j.items())
    if (k != "goal_offset" && k != "budget")
      return InvalidArgument("unknown protocol field '" + k + "' (known: goal_offset, budget)");
  FieldReader r(j, "protocol");
  EvalProtocol p = *this;
  p.goal_offset = static_cast<int>(r.OptionalInt("goal_offset", 1, 100000).value_or(goal_offset));
  p.budget = static_cast<int>(r.OptionalInt("budget", 1, 100000).value_or(budget));
  PRISM_RETURN_IF_ERROR(r.status());
  *this = p;
  return Status::Ok();
}

}  // namespace prism::contract
