// MakePlanner: the one factory of the Planner interface (planner.h), by update rule.
#pragma once

#include <memory>

#include "common/planning/method.h"
#include "common/planning/planner.h"
#include "common/planning/planner_config.h"

namespace prism {

// The planner of an optimizer: MppiPlanner for kMppi, CemPlanner for kCem, null for kNone (bc plans nothing).
std::unique_ptr<Planner> MakePlanner(Optimizer optimizer, const PlannerConfig& config);

}  // namespace prism
