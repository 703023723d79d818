// The nightly regression check: compare a fresh run of a pinned sweep (and the plan-call latency)
// with a stored baseline, and say whether anything got significantly worse.
//
// Success: per cell, McNemar's exact test over the episodes matched by (seed, episode index)
// between the baseline and the new run. A cell regresses when its success rate dropped and
// p < alpha / (number of cells) (Bonferroni: a nightly compares many cells, and one false alarm a
// week would train people to ignore it). With unchanged code the run is bit-identical to the
// baseline (every draw is seeded), so there are no discordant episodes and p = 1.
// Latency: the median plan-call time per task, by ratio; a regression when it exceeds
// 1 + latency_margin (shared machines are noisy: 0.5 by default).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"
#include "common/results/outcomes.h"

namespace prism::experiments {

struct NightlyThresholds {
  double alpha = 0.05;
  bool bonferroni = true;
  double latency_margin = 0.5;
};

// {"format": "prism-nightly-baseline-v1", "created", "commit", "spec", "planner_override",
//  "outcomes": OutcomeTable::ToJson(), "latency": {task: RunPlanBench JSON}}.
nlohmann::json MakeBaseline(const OutcomeTable& outcomes, const nlohmann::json& latency, const nlohmann::json& provenance);

struct NightlyComparison {
  bool regression = false;
  nlohmann::json report;  // cells, latency, regressions (one line each), thresholds
  std::string table;      // for people
};

// Compares a run with a baseline document. A cell of the baseline missing from the run is an
// error (the pinned sweep changed: record a new baseline on purpose with --update-baseline).
StatusOr<NightlyComparison> CompareWithBaseline(const nlohmann::json& baseline, const OutcomeTable& run,
                                                const nlohmann::json& latency, const NightlyThresholds& thresholds);

}  // namespace prism::experiments
