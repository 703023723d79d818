// Per-cell results of one sweep as JSON: the results model of common/results/outcomes.h (the same
// one `prism reproduce` and `prism nightly` use), rendered for /v1/sweeps/{id}/results and the dashboard.
//
// A cell is (task, method, K, s). For each cell: per seed the success rate over every stored episode of
// the seed (on a partial sweep, the episodes finished so far); the mean and sample std of those rates
// over seeds; the total episodes; the median of the episodes' ms per plan call; the model-set digests its
// episodes ran on (mixed_weights when more than one). Each cell is compared with the baseline cell of
// the same task and K whose method is `baseline` (same s too when the baseline uses one), on the episodes
// both cells have, matched by (seed, episode index), the same start and goal:
//   * paired t-test of the per-seed matched success rates over the seeds both have;
//   * McNemar's exact test over the matched episodes.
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
