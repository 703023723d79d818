#include "common/planning/make_planner.h"

#include "common/planning/cem/cem_planner.h"
#include "common/planning/mppi/mppi_planner.h"

namespace prism {

std::unique_ptr<Planner> MakePlanner(Optimizer optimizer, const PlannerConfig& config) {
  switch (optimizer) {
    case Optimizer::kMppi: return std::make_unique<MppiPlanner>(config);
    case Optimizer::kCem: return std::make_unique<CemPlanner>(config);
    case Optimizer::kNone: return nullptr;
  }
  return nullptr;
}

}  // namespace prism
