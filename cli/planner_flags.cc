#include "cli/planner_flags.h"

#include <nlohmann/json.hpp>

namespace prism::cli {

Status ApplyPlannerFlag(const std::string& text, PlannerConfig* config) {
  if (text.empty()) return Status::Ok();
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return InvalidArgument("--planner is not valid JSON");
  return config->ApplyJson(j);
}

StatusOr<nlohmann::json> ParseJsonArg(const std::string& flag, const std::string& text) {
  if (text.empty()) return nlohmann::json::object();
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return InvalidArgument(flag + " is not valid JSON: " + text);
  if (!j.is_object()) return InvalidArgument(flag + " must be a JSON object, got " + text);
  return j;
}

Status ParseMethodAndPlanner(const std::string& method_name, const std::string& planner_json, Method* method,
                             PlannerConfig* config) {
  PRISM_ASSIGN_OR_RETURN(*method, ParseMethod(method_name));
  return ApplyPlannerFlag(planner_json, config);
}

StatusOr<nlohmann::json> ParseProtocolFlag(const std::string& text) {
  if (text.empty()) return nlohmann::json::object();
  if (text == "heldout" || text == "reference") return nlohmann::json{{"mode", text}};
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return InvalidArgument("--protocol must be heldout, reference or a JSON object of protocol fields, got '" + text + "'");
  contract::EvalProtocol check;
  if (Status st = check.ApplyJson(j); !st.ok()) return InvalidArgument("--protocol: " + st.message());
  return j;
}

Status ApplyProtocolFlag(const std::string& text, contract::EvalProtocol* protocol) {
  PRISM_ASSIGN_OR_RETURN(nlohmann::json j, ParseProtocolFlag(text));
  if (Status st = protocol->ApplyJson(j); !st.ok()) return InvalidArgument("--protocol: " + st.message());
  return Status::Ok();
}

}  // namespace prism::cli
