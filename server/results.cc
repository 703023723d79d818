#include "server/results.h"

#include <cstdio>
#include <map>
#include <optional>
#include <tuple>

#include "common/stats/stats.h"

namespace prism::server {
namespace {

using nlohmann::json;

struct CellKey {
  std::string task, method;
  std::optional<int64_t> k;
  std::optional<double> s;
  auto Tie() const { return std::tie(task, method, k, s); }
  bool operator<(const CellKey& o) const { return Tie() < o.Tie(); }
  bool operator==(const CellKey& o) const { return Tie() == o.Tie(); }
};

struct Cell {
  CellKey key;
  std::map<int64_t, std::map<int, bool>> outcomes;  // seed -> episode -> success
  std::vector<double> ms_per_plan;
  double Rate(int64_t seed) const {
    const auto& eps = outcomes.at(seed);
    int ok = 0;
    for (const auto& [_, s] : eps) ok += s;
    return eps.empty() ? 0.0 : static_cast<double>(ok) / eps.size();
  }
};

json Opt(const std::optional<int64_t>& v) { return v ? json(*v) : json(nullptr); }
json Opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

const Cell* FindBaseline(const std::map<CellKey, Cell>& cells, const Cell& cell, const std::string& baseline) {
  const Cell* any = nullptr;
  for (const auto& [key, c] : cells) {
    if (key.task != cell.key.task || key.method != baseline || key.k != cell.key.k) continue;
    if (key.s == cell.key.s) return &c;
    if (!any) any = &c;
  }
  return any;
}

json Compare(const Cell& cell, const Cell& base) {
  json out = {{"baseline", {{"method", base.key.method}, {"K", Opt(base.key.k)}, {"s", Opt(base.key.s)}}}};
  std::vector<double> a, b;
  int discordant_b = 0, discordant_c = 0, matched_episodes = 0;
  for (const auto& [seed, eps] : cell.outcomes) {
    auto it = base.outcomes.find(seed);
    if (it == base.outcomes.end()) continue;
    a.push_back(cell.Rate(seed));
    b.push_back(base.Rate(seed));
    for (const auto& [e, success] : eps) {
      auto jt = it->second.find(e);
      if (jt == it->second.end()) continue;
      ++matched_episodes;
      if (success && !jt->second) ++discordant_b;
      if (!success && jt->second) ++discordant_c;
    }
  }
  json t = {{"matched_seeds", a.size()}};
  if (auto r = PairedTTest(a, b); r.ok()) {
    t["mean_diff"] = r->mean_diff;
    t["std_diff"] = r->std_diff;
    t["t"] = r->t ? json(*r->t) : json(nullptr);
    t["df"] = r->df;
    t["p_value"] = r->p_value;
  } else {
    double diff = 0;
    for (size_t i = 0; i < a.size(); ++i) diff += a[i] - b[i];
    t["mean_diff"] = a.empty() ? json(nullptr) : json(diff / a.size());
    t["t"] = nullptr;
    t["p_value"] = nullptr;
    t["note"] = "a paired t-test needs at least 2 seeds present in both cells";
  }
  out["paired_t"] = t;
  const McNemarResult m = McNemarExact(discordant_b, discordant_c);
  out["mcnemar"] = {{"matched_episodes", matched_episodes},
                    {"cell_only_successes", m.b},
                    {"baseline_only_successes", m.c},
                    {"p_value", m.p_value}};
  return out;
}

}  // namespace

json AggregateResults(const std::vector<EpisodeRow>& rows, const std::string& baseline) {
  std::map<CellKey, Cell> cells;
  for (const EpisodeRow& r : rows) {
    CellKey key{r.task, r.method, r.k, r.s};
    Cell& c = cells[key];
    c.key = key;
    c.outcomes[r.seed][r.episode] = r.success;
    c.ms_per_plan.push_back(r.ms_per_plan);
  }
  json out = json::array();
  for (const auto& [key, cell] : cells) {
    json per_seed = json::array();
    std::vector<double> rates;
    int64_t episodes = 0, successes = 0;
    for (const auto& [seed, eps] : cell.outcomes) {
      const double rate = cell.Rate(seed);
      rates.push_back(rate);
      episodes += static_cast<int64_t>(eps.size());
      for (const auto& [_, s] : eps) successes += s;
      per_seed.push_back({{"seed", seed}, {"success_rate", rate}, {"episodes", eps.size()}});
    }
    const MeanStd ms = ComputeMeanStd(rates);
    json c = {{"task", key.task},
              {"method", key.method},
              {"K", Opt(key.k)},
              {"s", Opt(key.s)},
              {"per_seed", per_seed},
              {"seeds", ms.n},
              {"mean", ms.mean},
              {"std", ms.std},
              {"episodes", episodes},
              {"successes", successes},
              {"median_ms_per_plan", Median(cell.ms_per_plan)},
              {"comparison", nullptr}};
    if (key.method != baseline)
      if (const Cell* base = FindBaseline(cells, cell, baseline)) c["comparison"] = Compare(cell, *base);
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
  }
  out += "baseline: " + results["baseline"].get<std::string>() + " (same task and K); success = mean over seeds\n";
  return out;
}

}  // namespace prism::server
