// The one results model: per-episode outcomes pooled by cell, per-seed rates, and the paired comparisons.
//
// Used by the server's /v1/sweeps/{id}/results and dashboard (server/results.h renders it as JSON), by
// `prism reproduce` (docs/REPRODUCTION.md) and by `prism nightly`, so all of them give the same numbers for
// the same episodes.
//
// A cell is (task, method, K, s, variant). K and s follow the axis rule (contract::AxesOf): K is absent for
// bc, s for methods without a prior scale; CellKey::Make applies it. The variant is the sweep's planner
// overrides (the server's results view is one sweep, so its variant is "{}"). Within a cell, outcomes are
// kept per (seed, episode index); the same (seed, episode) is the same start and goal in every cell of a
// task, which is what makes the comparisons paired.
//
// Rates are fractions in [0, 1]:
//   * a cell's per-seed rate counts every stored episode of that seed (on a partial sweep: those finished);
//   * a cell's rate is the mean +- std over its seeds' rates;
//   * a comparison of cell a with cell b uses only the episodes both have (matched by seed and index):
//     diff = mean over common seeds of (matched rate_a - matched rate_b); the paired t-test over those
//     seeds' matched rates (absent under two seeds); McNemar's exact test over the matched episodes.
//   On a complete sweep the matched rates are the per-seed rates.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/stats/stats.h"
#include "common/util/status.h"

namespace prism {

struct CellKey {
  std::string task, method;
  std::optional<int> k;     // absent: the method takes no K (bc)
  std::optional<double> s;  // absent: the method takes no prior scale
  std::string variant = "{}";
  auto Tie() const { return std::tie(task, method, k, s, variant); }
  bool operator<(const CellKey& o) const { return Tie() < o.Tie(); }
  bool operator==(const CellKey& o) const { return Tie() == o.Tie(); }
  std::string ToString() const;  // "pusht prism_mppi K=128 s=1 {}"
  // The key of (task, method, K, s, variant) with the axis rule applied (an unknown method keeps both).
  static CellKey Make(const std::string& task, const std::string& method, int k, double s = 1.0,
                      const std::string& variant = "{}");
};

struct CellOutcomes {
  std::map<int64_t, std::map<int, bool>> success;  // seed -> episode -> success
  std::vector<double> ms_per_plan;                 // one per episode that planned
  std::vector<double> prior_ms_per_plan;           // one per episode that planned (methods with a prior)
  std::set<std::string> models_sha256;             // model-set digests its episodes ran on (more than one: mixed)
  int Episodes() const;
  int Successes() const;
  std::vector<int64_t> Seeds() const;
  int SeedEpisodes(int64_t seed) const;
  double SeedRate(int64_t seed) const;  // every stored episode of the seed
  MeanStd Rate() const;                 // over seeds
};

struct Comparison {
  int seeds = 0;             // common seeds with at least one matched episode
  int episodes = 0;          // matched episodes
  double diff = 0;           // mean over common seeds of matched rate_a - matched rate_b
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
  // Adds one outcome directly (the server's stored rows).
  void Add(const CellKey& key, int64_t seed, int episode, bool success, int plan_calls, double ms_per_plan,
           double prior_ms_per_plan, const std::optional<std::string>& models_sha256);
  const CellOutcomes* Find(const CellKey& key) const;
  const std::map<CellKey, CellOutcomes>& cells() const { return cells_; }
  int repeats() const { return repeats_; }
  int conflicts() const { return conflicts_; }

  // Compact, exact serialisation: per cell and seed a string of '1'/'0'/'.' by episode index
  // (format prism-outcomes-v1; an absent K or s is written as 0, as in every earlier document), and the
  // determinism check's "repeats" and "conflicts" (0 when a document lacks them).
  nlohmann::json ToJson() const;
  static StatusOr<OutcomeTable> FromJson(const nlohmann::json& j);

 private:
  std::map<CellKey, CellOutcomes> cells_;
  int repeats_ = 0, conflicts_ = 0;
};

}  // namespace prism
