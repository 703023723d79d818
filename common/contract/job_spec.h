// JobSpec: one job of a sweep, as the server stores it and a worker runs it.
//
// The server expands a sweep into JobSpecs (server/sweep_spec.h), stores ToJson() as the job's
// payload and hands it to the worker that claims the job; the worker parses it with FromJson, the
// one parser of a payload, which names the first bad field and never throws. A payload that does not
// parse fails that job with the parser's message; the worker carries on with the next.
//
// Wire form (docs/api.md, "job"):
//   {"task": "pusht", "method": "prism_mppi", "K": 128, "s": 1.0, "seed": 0, "first_episode": 25,
//    "episodes": 25, "planner": {...PlannerConfig without samples and prior_scale...},
//    "protocol": {"goal_offset": 25, "budget": 50}, "models": null | "pusht-v2" | {"name", "sha256"}}
//
// K and s are stored once, at the top level, and only where the method uses them (the axis rule,
// AxesOf below): K is null for bc; s is null for methods without a prior scale. The planner object
// carries every other PlannerConfig field; FromJson puts K and s into `planner`. (Payloads written
// before this contract also repeat them inside "planner"; those are accepted when both copies agree.)
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/contract/eval_protocol.h"
#include "common/contract/model_ref.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"
#include "common/util/status.h"

namespace prism::contract {

// The task names a sweep may use, in registry order (tests/contract checks them against
// common/tasks' registry, which the server does not link).
const std::vector<std::string>& TaskNames();
// The method names, from common/planning/method.h.
const std::vector<std::string>& MethodNames();

// The axis rule: which of K and s identify a cell of `method`. bc plans nothing, so it has no K; only
// methods that fuse a scaled prior have an s (MethodUsesPriorScale).
struct CellAxes {
  std::optional<int> k;
  std::optional<double> s;
};
CellAxes AxesOf(Method method, int k, double s);

struct JobSpec {
  std::string task;
  Method method = Method::kPrismMppi;
  std::optional<int> k;     // set exactly when MethodUsesSamples(method)
  std::optional<double> s;  // set exactly when MethodUsesPriorScale(method)
  int64_t seed = 0;
  int first_episode = 0;
  int episodes = 0;
  PlannerConfig planner;  // planner.samples == *k and planner.prior_scale == *s where those are set
  EvalProtocol protocol;
  std::optional<ModelRef> models;  // absent: the set named after the task

  // The model set's name: models->name, or the task name.
  std::string ModelSetName() const { return models ? models->name : task; }

  nlohmann::json ToJson() const;
  static StatusOr<JobSpec> FromJson(const nlohmann::json& j);
};

}  // namespace prism::contract
