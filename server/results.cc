#include "server/results.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include "common/results/outcomes.h"
#include "common/stats/stats.h"

namespace prism::server {
namespace {

using nlohmann::json;

json Opt(const std::optional<int>& v) { return v ? json(*v) : json(nullptr); }
json Opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

const std::pair<const CellKey, CellOutcomes>* FindBaseline(const OutcomeTable& table, const CellKey& cell,
                                                             const std::string& baseline) {
  const std::pair<const CellKey, CellOutcomes>* any = nullptr;
  for (const auto& entry : table.cells()) {
    const CellKey& key = entry.first;
    if (key.task != cell.task || key.method != baseline || key.k != cell.k) continue;
    if (key.s == cell.s) return &entry;
    if (!any) any = &entry;
  }
  return any;
}

json CompareJson(const CellOutcomes& cell, const CellKey& base_key, const CellOutcomes& base) {
  const Comparison c = Compare(cell, base);
  json out = {{"baseline", {{"method", base_key.method}, {"K", Opt(base_key.k)}, {"s", Opt(base_key.s)}}}};
  json t = {{"matched_seeds", c.seeds}};
  if (c.t) {
    t["mean_diff"] = c.t->mean_diff;
    t["std_diff"] = c.t->std_diff;
    t["t"] = c.t->t ? json(*c.t->t) : json(nullptr);
    t["df"] = c.t->df;
    t["p_value"] = c.t->p_value;
  } else {
    t["mean_diff"] = c.seeds == 0 ? json(nullptr) : json(c.diff);
    t["t"] = nullptr;
    t["p_value"] = nullptr;
    t["note"] = "a paired t-test needs at least 2 seeds present in both cells";
  }
  out["paired_t"] = t;
  out["mcnemar"] = {{"matched_episodes", c.episodes},
                    {"cell_only_successes", c.mcnemar.b},
                    {"baseline_only_successes", c.mcnemar.c},
                    {"p_value", c.mcnemar.p_value}};
  return out;
}

}  // namespace

json AggregateResults(const std::vector<EpisodeRow>& rows, const std::string& baseline) {
  OutcomeTable table;
  for (const EpisodeRow& r : rows) {
    CellKey key{r.task, r.method, std::nullopt, r.s, "{}"};
    if (r.k) key.k = static_cast<int>(*r.k);
    // median_ms_per_plan counts every stored episode (a real episode always plans at least once).
    table.Add(key, r.seed, r.episode, r.success, std::max(1, r.plan_calls), r.ms_per_plan, 0.0, r.models_sha256);
  }
  json out = json::array();
  for (const auto& [key, cell] : table.cells()) {
    json per_seed = json::array();
    for (int64_t seed : cell.Seeds())
      per_seed.push_back({{"seed", seed}, {"success_rate", cell.SeedRate(seed)}, {"episodes", cell.SeedEpisodes(seed)}});
    const MeanStd ms = cell.Rate();
    json c = {{"task", key.task},
              {"method", key.method},
              {"K", Opt(key.k)},
              {"s", Opt(key.s)},
              {"per_seed", per_seed},
              {"seeds", ms.n},
              {"mean", ms.mean},
              {"std", ms.std},
              {"episodes", cell.Episodes()},
              {"successes", cell.Successes()},
              {"median_ms_per_plan", Median(cell.ms_per_plan)},
              {"models_sha256", std::vector<std::string>(cell.models_sha256.begin(), cell.models_sha256.end())},
              {"mixed_weights", cell.models_sha256.size() > 1},
              {"comparison", nullptr}};
    if (key.method != baseline)
      if (const auto* base = FindBaseline(table, key, baseline)) c["comparison"] = CompareJson(cell, base->first, base->second);
    out.push_back(std::move(c));
  }
  return {{"baseline", baseline}, {"cells", out}};
}

std::string ResultsTable(const json& results) {
  auto num = [](const json& v, const char* fmt) {
    if (v.is_null()) return std::string("-");
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, v.get<double>());
    return std::string(buf);
  };
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-6s %-11s %6s %6s %5s %8s %8s %7s %9s %11s %9s %9s\n", "task", "method", "K", "s", "seeds",
                "episodes", "success", "std", "ms/plan", "d_vs_base", "p_t", "p_mcnemar");
  out += line;
  for (const json& c : results["cells"]) {
    const json& cmp = c["comparison"];
    std::snprintf(line, sizeof line, "%-6s %-11s %6s %6s %5d %8lld %7.1f%% %6.1f%% %9s %11s %9s %9s\n",
                  c["task"].get<std::string>().c_str(), c["method"].get<std::string>().c_str(),
                  c["K"].is_null() ? "-" : std::to_string(c["K"].get<int64_t>()).c_str(), num(c["s"], "%.2f").c_str(),
                  c["seeds"].get<int>(), static_cast<long long>(c["episodes"].get<int64_t>()), 100 * c["mean"].get<double>(),
                  100 * c["std"].get<double>(), num(c["median_ms_per_plan"], "%.1f").c_str(),
                  cmp.is_null() ? "-" : num(cmp["paired_t"]["mean_diff"], "%+.3f").c_str(),
                  cmp.is_null() ? "-" : num(cmp["paired_t"]["p_value"], "%.4f").c_str(),
                  cmp.is_null() ? "-" : num(cmp["mcnemar"]["p_value"], "%.4f").c_str());
    out += line;
    if (c.value("mixed_weights", false)) out += "  ^ WARNING: this cell's episodes ran on different weights (see models_sha256)\n";
  }
  out += "baseline: " + results["baseline"].get<std::string>() + " (same task and K); success = mean over seeds\n";
  return out;
}

}  // namespace prism::server
