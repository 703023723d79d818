// Per-episode outcomes of finished sweeps, pooled by cell, and the comparisons the reports make.
//
// A cell is (task, method, K, s, variant): K is 0 for bc, s is 0 for methods without a prior, and
// the variant is the sweep's planner overrides (PlannerVariant). Within a cell, outcomes are kept
// per (seed, episode index); the same (seed, episode) is the same start and goal in every cell of
// a task, which is what makes the comparisons paired.
//
// Rates are fractions in [0, 1]. A comparison of cell a with cell b uses only what both have:
//   * diff = mean over common seeds of (rate_a - rate_b);
//   * the paired t-test over those seeds' rates (absent under two seeds);
//   * McNemar's exact test over the matched episodes.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/stats/stats.h"
#include "common/util/status.h"

namespace prism::experiments {

struct CellKey {
  std::string task, method;
  int K = 0;       // 0: the method takes no K (bc)
  double s = 0;    // 0: the method takes no prior scale
  std::string variant = "{}";
  auto Tie() const { return std::tie(task, method, K, s, variant); }
  bool operator<(const CellKey& o) const { return Tie() < o.Tie(); }
  bool operator==(const CellKey& o) const { return Tie() == o.Tie(); }
  std::string ToString() const;  // "pusht prism_mppi K=128 s=1 {}"
};

struct CellOutcomes {
  std::map<int64_t, std::map<int, bool>> success;  // seed -> episode -> success
  std::vector<double> ms_per_plan;                 // one per episode that planned
  std::vector<double> prior_ms_per_plan;           // one per episode that planned (methods with a prior)
  int Episodes() const;
  int Successes() const;
  std::vector<int64_t> Seeds() const;
  double SeedRate(int64_t seed) const;
  MeanStd Rate() const;  // over seeds
};

struct Comparison {
  int seeds = 0;             // common seeds
  int episodes = 0;          // matched episodes
  double diff = 0;           // mean over common seeds of rate_a - rate_b
  std::optional<PairedTTestResult> t;  // needs >= 2 common seeds
  McNemarResult mcnemar;     // b: a only, c: b only
  nlohmann::json ToJson() const;
};

Comparison Compare(const CellOutcomes& a, const CellOutcomes& b);

class OutcomeTable {
 public:
  // Adds one server episode row (GET /v1/sweeps/{id}/episodes) under `variant`. A second outcome
  // for the same cell, seed and episode is checked against the first: `*conflicts` counts those
  // that differ (determinism says none), `*repeats` all of them.
  Status AddEpisode(const nlohmann::json& row, const std::string& variant);
  const CellOutcomes* Find(const CellKey& key) const;
  const std::map<CellKey, CellOutcomes>& cells() const { return cells_; }
  int repeats() const { return repeats_; }
  int conflicts() const { return conflicts_; }

  // Compact, exact serialisation: per cell and seed a string of '1'/'0'/'.' by episode index.
  nlohmann::json ToJson() const;
  static StatusOr<OutcomeTable> FromJson(const nlohmann::json& j);

 private:
  std::map<CellKey, CellOutcomes> cells_;
  int repeats_ = 0, conflicts_ = 0;
};

}  // namespace prism::experiments
