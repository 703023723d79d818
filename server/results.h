// Aggregating per-episode rows into per-cell results with statistics.
//
// A cell is (task, method, K, s). For each cell: per seed the success rate
// (successes / episodes, in [0, 1]); the mean and sample std of those rates over
// seeds; the total episodes; the median of the episodes' ms per plan call.
// Each cell is compared with the baseline cell of the same task and K whose
// method is `baseline` (same s too when the baseline uses one):
//   * paired t-test of the per-seed success rates over the seeds both have;
//   * McNemar's exact test over the episodes both have, matched by
//     (seed, episode index): the same start and goal.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/job_store.h"

namespace prism::server {

// {"baseline": ..., "cells": [...]}; the layout is documented in docs/api.md.
nlohmann::json AggregateResults(const std::vector<EpisodeRow>& rows, const std::string& baseline);

// The same results as a fixed-width text table (GET .../results?format=text).
std::string ResultsTable(const nlohmann::json& results);

}  // namespace prism::server
