#include "experiments/nightly.h"

#include <cstdio>
#include <sstream>

namespace prism::experiments {

using nlohmann::json;

namespace {
std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
}  // namespace

json MakeBaseline(const OutcomeTable& outcomes, const json& latency, const json& provenance) {
  json b = provenance;
  b["format"] = "prism-nightly-baseline-v1";
  b["outcomes"] = outcomes.ToJson();
  b["latency"] = latency;
  return b;
}

StatusOr<NightlyComparison> CompareWithBaseline(const json& baseline, const OutcomeTable& run, const json& latency,
                                                const NightlyThresholds& th) {
  if (!baseline.is_object() || baseline.value("format", "") != "prism-nightly-baseline-v1" || !baseline.contains("outcomes"))
    return InvalidArgument("not a prism-nightly-baseline-v1 document (record one with `prism nightly --update-baseline`)");
  PRISM_ASSIGN_OR_RETURN(OutcomeTable base, OutcomeTable::FromJson(baseline["outcomes"]));
  NightlyComparison out;
  const int ncells = static_cast<int>(base.cells().size());
  const double alpha = th.bonferroni && ncells > 0 ? th.alpha / ncells : th.alpha;
  json cells = json::array(), regressions = json::array();
  std::ostringstream t;
  t << "cell                                        baseline     now    diff   McNemar p  verdict\n";
  for (const auto& [key, bcell] : base.cells()) {
    const CellOutcomes* now = run.Find(key);
    if (!now)
      return FailedPrecondition("the run has no cell '" + key.ToString() + "' that the baseline has: the pinned sweep " +
                                "changed; record a new baseline on purpose with --update-baseline");
    const Comparison c = Compare(*now, bcell);
    if (c.episodes == 0)
      return FailedPrecondition("cell '" + key.ToString() + "': no episodes match the baseline's (seeds or episode counts changed)");
    // Rates over the matched episodes only.
    int ok_now = 0, ok_base = 0;
    for (const auto& [seed, eps] : bcell.success) {
      auto it = now->success.find(seed);
      if (it == now->success.end()) continue;
      for (const auto& [e, ok] : eps) {
        auto jt = it->second.find(e);
        if (jt == it->second.end()) continue;
        ok_base += ok;
        ok_now += jt->second;
      }
    }
    const double rb = static_cast<double>(ok_base) / c.episodes, rn = static_cast<double>(ok_now) / c.episodes;
    const bool worse = rn < rb && c.mcnemar.p_value < alpha;
    const bool better = rn > rb && c.mcnemar.p_value < alpha;
    const std::string verdict = worse ? "REGRESSION" : better ? "improved" : "ok";
    cells.push_back({{"cell", key.ToString()}, {"task", key.task}, {"method", key.method}, {"K", key.k.value_or(0)}, {"s", key.s.value_or(0.0)},
                     {"sweep", key.variant}, {"episodes", c.episodes}, {"baseline_rate", rb}, {"rate", rn}, {"diff", rn - rb},
                     {"now_only", c.mcnemar.b}, {"baseline_only", c.mcnemar.c}, {"p_value", c.mcnemar.p_value}, {"verdict", verdict}});
    char line[256];
    std::snprintf(line, sizeof line, "%-42s %8.1f%% %6.1f%% %+6.1f  %10.3g  %s\n", key.ToString().substr(0, 42).c_str(), 100 * rb,
                  100 * rn, 100 * (rn - rb), c.mcnemar.p_value, verdict.c_str());
    t << line;
    if (worse) {
      out.regression = true;
      regressions.push_back(key.ToString() + ": success " + Fmt("%.1f", 100 * rb) + "% -> " + Fmt("%.1f", 100 * rn) + "% (" +
                            Fmt("%+.1f", 100 * (rn - rb)) + " pp over " + std::to_string(c.episodes) +
                            " matched episodes, McNemar p = " + Fmt("%.3g", c.mcnemar.p_value) + " < " + Fmt("%.3g", alpha) + ")");
    }
  }
  json lat = json::array();
  const json base_lat = baseline.value("latency", json::object());
  if (!latency.empty() && !base_lat.empty()) {
    t << "\nlatency (median ms per plan call)            baseline     now   ratio  limit      verdict\n";
    for (const auto& [task, b] : base_lat.items()) {
      if (!latency.contains(task) || !latency[task].is_object() || !b.is_object()) {
        lat.push_back({{"task", task}, {"verdict", "missing"}});
        t << task << ": no latency measured in this run (the baseline has one)\n";
        continue;
      }
      const double mb = b.value("ms_per_plan_median", 0.0), mn = latency[task].value("ms_per_plan_median", 0.0);
      if (mb <= 0) continue;
      const double ratio = mn / mb;
      const bool worse = ratio > 1 + th.latency_margin;
      lat.push_back({{"task", task}, {"baseline_ms", mb}, {"ms", mn}, {"ratio", ratio}, {"limit", 1 + th.latency_margin},
                     {"verdict", worse ? "REGRESSION" : "ok"}});
      char line[256];
      std::snprintf(line, sizeof line, "%-42s %8.1f %7.1f %7.2f  %5.2f      %s\n", (task + " " + b.value("method", "") + " K=" +
                    std::to_string(b.value("K", 0))).c_str(), mb, mn, ratio, 1 + th.latency_margin, worse ? "REGRESSION" : "ok");
      t << line;
      if (worse) {
        out.regression = true;
        regressions.push_back(task + " plan-call latency: " + Fmt("%.1f", mb) + " ms -> " + Fmt("%.1f", mn) + " ms (x" +
                              Fmt("%.2f", ratio) + " > x" + Fmt("%.2f", 1 + th.latency_margin) + ")");
      }
    }
  }
  if (!lat.empty() && baseline.contains("machine"))
    t << "(latency baseline recorded on: " << baseline.value("machine", std::string("?")) << ")\n";
  out.report = {{"regression", out.regression},
                {"regressions", regressions},
                {"cells", cells},
                {"latency", lat},
                {"thresholds", {{"alpha", th.alpha}, {"alpha_per_cell", alpha}, {"bonferroni", th.bonferroni},
                                {"latency_margin", th.latency_margin}}},
                {"baseline", {{"created", baseline.value("created", "")}, {"commit", baseline.value("commit", "")}}}};
  out.table = t.str();
  return out;
}

}  // namespace prism::experiments
