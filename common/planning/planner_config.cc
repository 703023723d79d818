#include "common/planning/planner_config.h"

#include <nlohmann/json.hpp>
#include <string>

namespace prism {
namespace {

template <typename T>
Status ReadField(const nlohmann::json& j, const std::string& key, T* out) {
  const auto& v = j.at(key);
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) return InvalidArgument("planner." + key + " must be true or false, got " + v.dump());
    *out = v.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) return InvalidArgument("planner." + key + " must be an integer, got " + v.dump());
    *out = v.get<T>();
  } else {
    if (!v.is_number()) return InvalidArgument("planner." + key + " must be a number, got " + v.dump());
    *out = v.get<T>();
  }
  return Status::Ok();
}

}  // namespace

Status PlannerConfig::Validate() const {
  auto bad = [](const std::string& field, const std::string& value, const std::string& rule) {
    return InvalidArgument("planner." + field + " = " + value + " is invalid: " + rule);
  };
  if (iterations < 1) return bad("iterations", std::to_string(iterations), "must be >= 1");
  if (horizon < 1) return bad("horizon", std::to_string(horizon), "must be >= 1");
  if (action_block < 1) return bad("action_block", std::to_string(action_block), "must be >= 1");
  if (samples < 1) return bad("samples", std::to_string(samples), "K must be >= 1");
  if (!(temperature > 0)) return bad("temperature", std::to_string(temperature), "must be > 0");
  if (topk < 0) return bad("topk", std::to_string(topk), "must be >= 0 (0 = all candidates)");
  if (!(sigma_pi > 0)) return bad("sigma_pi", std::to_string(sigma_pi), "must be > 0");
  if (!(sigma_floor >= 0)) return bad("sigma_floor", std::to_string(sigma_floor), "must be >= 0");
  if (!(prior_scale > 0)) return bad("prior_scale", std::to_string(prior_scale), "s must be > 0");
  if (receding_horizon < 0 || receding_horizon > horizon)
    return bad("receding_horizon", std::to_string(receding_horizon), "must be in [0, horizon]");
  if (observed_history < 0) return bad("observed_history", std::to_string(observed_history), "must be >= 0");
  return Status::Ok();
}

Status PlannerConfig::ApplyJson(const nlohmann::json& j) {
  if (!j.is_object()) return InvalidArgument("planner overrides must be a JSON object, got " + j.dump());
  PlannerConfig c = *this;
  for (const auto& [key, _] : j.items()) {
    Status s;
    if (key == "iterations") s = ReadField(j, key, &c.iterations);
    else if (key == "horizon") s = ReadField(j, key, &c.horizon);
    else if (key == "action_block") s = ReadField(j, key, &c.action_block);
    else if (key == "samples") s = ReadField(j, key, &c.samples);
    else if (key == "temperature") s = ReadField(j, key, &c.temperature);
    else if (key == "topk") s = ReadField(j, key, &c.topk);
    else if (key == "sigma_pi") s = ReadField(j, key, &c.sigma_pi);
    else if (key == "sigma_floor") s = ReadField(j, key, &c.sigma_floor);
    else if (key == "prior_scale") s = ReadField(j, key, &c.prior_scale);
    else if (key == "receding_horizon") s = ReadField(j, key, &c.receding_horizon);
    else if (key == "clip_actions") s = ReadField(j, key, &c.clip_actions);
    else if (key == "precision") {
      const auto& v = j.at(key);
      if (!v.is_string() || !ParsePrecision(v.get<std::string>(), &c.precision))
        return InvalidArgument("planner.precision must be \"fp32\" or \"bf16\", got " + v.dump());
    } else
      return InvalidArgument("unknown planner field '" + key +
                             "' (known: iterations, horizon, action_block, samples, temperature, topk, "
                             "sigma_pi, sigma_floor, prior_scale, receding_horizon, clip_actions, precision)");
    PRISM_RETURN_IF_ERROR(s);
  }
  PRISM_RETURN_IF_ERROR(c.Validate());
  *this = c;
  return Status::Ok();
}

nlohmann::json PlannerConfig::ToJson() const {
  nlohmann::json j = {{"iterations", iterations},   {"horizon", horizon},         {"action_block", action_block},
          {"samples", samples},         {"temperature", temperature}, {"topk", topk},
          {"sigma_pi", sigma_pi},       {"sigma_floor", sigma_floor}, {"prior_scale", prior_scale},
          {"receding_horizon", receding_horizon}, {"clip_actions", clip_actions}};
  if (precision != Precision::kFp32) j["precision"] = PrecisionName(precision);
  return j;
}

}  // namespace prism
