#include "experiments/reproduction_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "common/contract/job_spec.h"
#include "common/planning/method.h"
#include "common/stats/stats.h"
#include "experiments/svg_plot.h"

namespace prism::experiments {

using nlohmann::json;

namespace {

const std::vector<std::string>& kTasks = contract::TaskNames();
const std::vector<int> kKs = {32, 64, 128};

std::string TaskName(const std::string& t) { return t == "pusht" ? "PushT" : t == "cube" ? "Cube" : t; }

// bc and dp: one cell per task (no K), shown in the K = 32 column.
bool PlannerFree(const std::string& m) { return m == "bc" || m == "dp"; }

// Whether any task has a dp cell (the DP row and claims appear only then).
bool HasDp(const OutcomeTable& t) {
  for (const auto& task : kTasks)
    if (t.Find(CellKey::Make(task, "dp", 0))) return true;
  return false;
}

std::string MethodName(const std::string& m) {
  static const std::map<std::string, std::string> names = {
      {"bc", "BC-only (prior mean)"}, {"mppi", "Vanilla MPPI"}, {"mppi_warm", "Warm-start MPPI"},
      {"prism_mppi", "PRISM-MPPI"},   {"prism_cem", "PRISM-CEM"}, {"cem", "CEM"}, {"oracle_mppi", "Oracle MPPI"}, {"oracle_cem", "Oracle CEM"},
      {"dp", "Diffusion Policy (dp)"}};
  auto it = names.find(m);
  return it == names.end() ? m : it->second;
}

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string P(double p) { return p < 1e-4 ? Fmt("%.1e", p) : Fmt("%.2g", p); }
std::string Pp(double diff) { return Fmt("%+.1f pp", 100 * diff); }

std::string Ours(const CellOutcomes* c) {
  if (!c) return "-";
  const MeanStd r = c->Rate();
  if (r.n < 2) return Fmt("%.0f", 100 * r.mean);
  return Fmt("%.0f", 100 * r.mean) + " ± " + Fmt("%.0f", 100 * r.std);
}

// The paper's number for task/method/K ("-" where the paper has none).
std::string Paper(const json& paper, const std::string& task, const std::string& method, int K) {
  const json* p = &paper;
  for (const std::string& k : {std::string("success"), task, method}) {
    if (!p->contains(k)) return "";
    p = &(*p)[k];
  }
  const std::string kk = PlannerFree(method) ? "-" : std::to_string(K);
  if (!p->contains(kk)) return "";
  const json& v = (*p)[kk];
  return Fmt("%.0f", v[0].get<double>()) + " ± " + Fmt("%.0f", v[1].get<double>());
}

std::string Both(const OutcomeTable& t, const json& paper, const std::string& task, const std::string& method, int K) {
  const std::string ours = Ours(t.Find(CellKey::Make(task, method, K)));
  const std::string theirs = Paper(paper, task, method, K);
  return theirs.empty() ? ours : ours + " (" + theirs + ")";
}

double MedianOf(const std::vector<double>& v) { return Median(v); }

enum class Verdict { kHolds, kFails, kInconclusive, kMissing };

std::string VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kHolds: return "holds";
    case Verdict::kFails: return "does not hold";
    case Verdict::kInconclusive: return "inconclusive";
    case Verdict::kMissing: return "not run";
  }
  return "?";
}

enum class Rule { kBeats, kAtLeast, kWithin };

struct Check {
  std::string label;  // "PushT K=32"
  Verdict verdict = Verdict::kMissing;
  std::string evidence;
  std::string evidence_extra;  // rule-specific detail appended to the evidence
  json comparison;
};

Check RunCheck(const OutcomeTable& t, const std::string& label, const CellKey& a, const CellKey& b, Rule rule, double alpha,
               double within) {
  Check c;
  c.label = label;
  const CellOutcomes* ca = t.Find(a);
  const CellOutcomes* cb = t.Find(b);
  if (!ca || !cb) {
    c.evidence = label + ": not run";
    return c;
  }
  const Comparison cmp = Compare(*ca, *cb);
  if (cmp.episodes == 0) {
    c.evidence = label + ": no matched episodes";
    return c;
  }
  const double p = cmp.mcnemar.p_value;
  const double d = cmp.diff;
  switch (rule) {
    case Rule::kBeats:
      c.verdict = d > 0 && p < alpha ? Verdict::kHolds : d <= 0 ? Verdict::kFails : Verdict::kInconclusive;
      break;
    case Rule::kAtLeast:
      c.verdict = d >= 0 ? Verdict::kHolds : p < alpha ? Verdict::kFails : Verdict::kInconclusive;
      break;
    case Rule::kWithin: {
      // Equivalence by confidence interval of the paired difference over matched episodes
      // (se of a difference of paired proportions): the 90 % interval inside +-d holds (TOST at
      // alpha = 0.05), the 95 % interval entirely outside +-d does not hold.
      const double n = cmp.episodes, b = cmp.mcnemar.b, cc = cmp.mcnemar.c;
      const double dm = (b - cc) / n;
      const double se = std::sqrt(std::max(0.0, (b + cc) - (b - cc) * (b - cc) / n)) / n;
      if (std::fabs(dm) + 1.645 * se <= within) c.verdict = Verdict::kHolds;
      else if (dm - 1.96 * se > within || dm + 1.96 * se < -within) c.verdict = Verdict::kFails;
      else c.verdict = Verdict::kInconclusive;
      c.evidence_extra = ", 90 % CI " + Fmt("%+.1f", 100 * (dm - 1.645 * se)) + ".." + Fmt("%+.1f", 100 * (dm + 1.645 * se)) + " pp";
      break;
    }
  }
  c.evidence = label + " " + Fmt("%.0f", 100 * ca->Rate().mean) + " vs " + Fmt("%.0f", 100 * cb->Rate().mean) + " (" + Pp(d) +
               ", p=" + P(p) + c.evidence_extra + ")";
  c.comparison = cmp.ToJson();
  c.comparison["a"] = a.ToString();
  c.comparison["b"] = b.ToString();
  c.comparison["verdict"] = VerdictName(c.verdict);
  return c;
}

Verdict Combine(const std::vector<Check>& checks) {
  bool any_missing = false, any_fail = false, all_hold = true;
  for (const auto& c : checks) {
    any_missing |= c.verdict == Verdict::kMissing;
    any_fail |= c.verdict == Verdict::kFails;
    all_hold &= c.verdict == Verdict::kHolds;
  }
  if (any_fail) return Verdict::kFails;
  if (any_missing) return Verdict::kMissing;
  return all_hold ? Verdict::kHolds : Verdict::kInconclusive;
}

struct ClaimRow {
  std::string claim;
  Verdict verdict;
  std::string evidence;
  json comparisons = json::array();
  std::map<std::string, Verdict> per_task;  // the same rule over one task's comparisons
};

ClaimRow MakeClaim(const std::string& claim, const std::vector<Check>& checks) {
  ClaimRow r{claim, Combine(checks), "", json::array(), {}};
  for (const auto& c : checks) {
    r.evidence += (r.evidence.empty() ? "" : "; ") + c.evidence + " " + VerdictName(c.verdict);
    if (!c.comparison.is_null()) r.comparisons.push_back(c.comparison);
  }
  for (const auto& task : kTasks) {
    std::vector<Check> mine;
    for (const auto& c : checks)
      if (c.label.rfind(TaskName(task), 0) == 0) mine.push_back(c);
    if (!mine.empty()) r.per_task[task] = Combine(mine);
  }
  return r;
}

// Parses a variant string's sigma_floor (nullopt when it has none).
std::optional<double> FloorOf(const std::string& variant) {
  json v = json::parse(variant, nullptr, false);
  if (v.is_discarded() || !v.is_object() || !v.contains("sigma_floor")) return std::nullopt;
  return v["sigma_floor"].get<double>();
}

std::string SuccessTable(const OutcomeTable& t, const json& paper, const std::vector<std::string>& methods) {
  std::ostringstream o;
  o << "| method | PushT K=32 | K=64 | K=128 | Cube K=32 | K=64 | K=128 |\n| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& m : methods) {
    o << "| " << MethodName(m);
    for (const auto& task : kTasks)
      for (int K : kKs) {
        if (PlannerFree(m) && K != 32) o << " | ″";
        else o << " | " << Both(t, paper, task, m, K);
      }
    o << " |\n";
  }
  return o.str();
}

// Adds the cell's mean +- std success rate at x (nothing when the cell was not run).
void AddPoint(PlotSeries& s, double x, const CellOutcomes* c) {
  if (!c) return;
  s.x.push_back(x);
  s.y.push_back(c->Rate().mean);
  s.err.push_back(c->Rate().std);
}

// ---- One function per section of the document, in order.

// The provenance table, the reading guide and the warnings.
void WriteHeader(const OutcomeTable& t, const json& run, std::ostringstream& md) {
  md << "# Reproducing the paper's experiments\n\n";
  md << "Generated by `" << run.value("command", "prism reproduce") << "` — do not edit by hand; re-run it.\n\n";
  md << "| | |\n| --- | --- |\n";
  md << "| date | " << run.value("date", "?") << " |\n";
  md << "| commit (when the binary was configured) | " << run.value("commit", "?") << " |\n";
  if (run.contains("code")) md << "| code (digest of the prism binary that ran the episodes) | " << run.value("code", "?") << " |\n";
  if (run.contains("models"))
    for (const auto& [task, digest] : run["models"].items()) md << "| models/" << task << " | " << digest.get<std::string>() << " |\n";
  std::map<std::string, std::set<std::string>> reported;  // task -> the model-set digests workers reported
  std::vector<std::string> mixed;
  for (const auto& [k, c] : t.cells()) {
    reported[k.task].insert(c.models_sha256.begin(), c.models_sha256.end());
    if (c.models_sha256.size() > 1) mixed.push_back(k.ToString());
  }
  for (const auto& [task, digests] : reported) {
    if (digests.empty()) continue;
    std::string list;
    for (const auto& d : digests) list += (list.empty() ? "`" : ", `") + d + "`";
    md << "| weights the workers reported for " << task << " (model-set SHA-256) | " << list << " |\n";
  }
  md << "| machine | " << run.value("machine", "?") << " |\n";
  md << "| evaluation protocol (docs/protocols.md) | "
     << (run.contains("protocol") ? run["protocol"].value("mode", "heldout") : std::string("heldout")) << " |\n";
  md << "| experiments | " << run.value("experiments", json::array()).dump() << " |\n";
  std::set<int64_t> seeds;
  for (const auto& [k, c] : t.cells())
    for (int64_t sd : c.Seeds()) seeds.insert(sd);
  std::string seed_list;
  for (int64_t sd : seeds) seed_list += (seed_list.empty() ? "" : ", ") + std::to_string(sd);
  md << "| episodes per seed | " << run.value("episodes", json(nullptr)).dump() << " (seeds " << seed_list
     << "; the paper: 0, 1, 42 at 50 episodes) |\n";
  if (run.contains("wall_seconds"))
    md << "| wall time of the run | " << Fmt("%.1f", run["wall_seconds"].get<double>() / 60.0) << " min (" << run.value("workers", 0)
       << (run.value("workers", 0) == 1 ? " worker; " : " workers; ") << run.value("episodes_total", 0) << " episodes"
       << (run.value("reused", false) ? "; some sweeps were already in the database and were reused" : "") << ") |\n";
  if (run.value("cells_total", 0) > 0 && run.contains("sweeps_seconds") && !run.value("reused", false))
    md << "| time per cell | " << Fmt("%.1f", run["sweeps_seconds"].get<double>() / run["cells_total"].get<double>()) << " s over "
       << run["cells_total"].get<int>() << " cells (a cell = one task, method, K, s and planner setting, over all its seeds; the paper: 1-2 GPU "
          "minutes per cell) |\n";
  md << "\nNumbers are success rates in percent, **mean ± std over seeds** of the per-seed rate; the paper's number "
        "is in brackets. Protocol: `../shared/reference/protocol.md` section 4 (goal 25 steps ahead, budget 50 steps), "
        "planner J = 30, H = 5, action block 5, temperature 0.5, s = 1, σ floor 0.05 unless a table says otherwise. "
        "The world models are this project's own (`models/<task>/card.md`), not LeWM's, so absolute numbers are "
        "expected to differ; the claims below are about differences between methods on the same model.\n\n";
  if (!mixed.empty()) {
    md << "**Warning: these cells' episodes ran on different weight files** (workers reported more than one model-set "
          "digest), so their rates mix models:";
    for (const auto& m : mixed) md << " " << m << ";";
    md << "\n\n";
  }
  if (t.repeats() > 0)
    md << "Determinism check: " << t.repeats() << " episodes were run twice (cells shared by two experiments); "
       << t.conflicts() << " of them differed.\n\n";
}

// Section 1: the main table (paper Table 1), success against K, paired statistics against vanilla MPPI.
void WriteMainResult(const ReportInputs& in, const OutcomeTable& t, const json& paper, std::ostringstream& md, Report& rep) {
  const bool dp = HasDp(t);
  const std::vector<std::string> main_methods =
      dp ? std::vector<std::string>{"bc", "dp", "mppi", "prism_mppi"} : std::vector<std::string>{"bc", "mppi", "prism_mppi"};
  md << "## 1. Main result (paper Table 1)\n\n" << SuccessTable(t, paper, main_methods);
  md << (dp ? "\nDiffusion Policy (method `dp`): a goal-conditioned UNet1D over 28-step action chunks on the frozen world "
              "model's embeddings, 10 DDIM steps per chunk, the first `execute` steps of each chunk run (the shipped "
              "files: 8; models/<task>/card.md) (the paper's has its own 224 px image encoder and 19.3 M "
              "parameters; docs/MODELS.md). The DINO-WM-style encoder ablation of the paper's Table 1 is not part of this system.\n\n"
            : "\nDiffusion Policy (method `dp`) was not in this run; the DINO-WM-style encoder ablation of the paper's Table 1 "
              "is not part of this system.\n\n");
  for (const auto& task : kTasks) {
    PlotSpec p;
    p.title = TaskName(task) + ": success rate against K";
    p.x_label = "K (candidates per iteration)";
    p.log_x = true;
    for (const std::string m : {"mppi", "mppi_warm", "prism_mppi", "prism_cem"}) {
      PlotSeries s{MethodName(m), {}, {}, {}};
      for (int K : kKs) AddPoint(s, K, t.Find(CellKey::Make(task, m, K)));
      if (!s.x.empty()) p.series.push_back(s);
    }
    if (const CellOutcomes* c = t.Find(CellKey::Make(task, "bc", 0))) p.references.push_back({"BC-only", c->Rate().mean});
    if (p.series.empty()) continue;
    const std::string file = in.plots_dir + "/success-vs-K-" + task + ".svg";
    rep.files[file] = RenderSvg(p);
    md << "![" << p.title << "](" << file << ")\n";
  }
  if (in.other_protocol != nullptr) {
    const std::string mine = in.run.contains("protocol") ? in.run["protocol"].value("mode", "heldout") : "heldout";
    md << "\n### The main table under both protocols\n\n"
          "Success % (mean ± std over seeds). `heldout` draws start/goal pairs from a separate evaluation set and "
          "re-renders its frames; `reference` runs the paper's stack's protocol (pairs from the training set, stored "
          "frames, the set-state substep, no floor on vanilla CEM, history 1, shifted warm start; docs/protocols.md). "
          "The two columns use different pairs, so they are not matched episodes. The claims below use this "
          "document's protocol ("
       << mine << ").\n\n| task | method | K | " << mine << " | " << in.other_protocol_name
       << " | paper |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& task : kTasks)
      for (const std::string& m : main_methods)
        for (int K : kKs) {
          if (PlannerFree(m) && K != kKs[0]) continue;
          const CellOutcomes* a = t.Find(CellKey::Make(task, m, K));
          const CellOutcomes* b = in.other_protocol->Find(CellKey::Make(task, m, K));
          if (!a && !b) continue;
          md << "| " << TaskName(task) << " | " << MethodName(m) << " | " << (PlannerFree(m) ? std::string("-") : std::to_string(K))
             << " | " << Ours(a) << " | " << Ours(b) << " | " << Paper(paper, task, m, K) << " |\n";
        }
  }
  md << "\n### Paired statistics against vanilla MPPI (same task and K)\n\n"
        "diff = mean over seeds of (method − vanilla); paired t over the seeds; McNemar's exact test over the matched "
        "episodes (same seed and episode index = same start and goal; a/b = episodes only the method / only vanilla "
        "solved).\n\n| task | K | method | ours | vanilla | diff | paired t (p) | McNemar a/b (p) |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& task : kTasks)
    for (int K : kKs)
      for (const std::string m : {"bc", "mppi_warm", "prism_mppi", "prism_cem"}) {
        const CellOutcomes* a = t.Find(CellKey::Make(task, m, K));
        const CellOutcomes* b = t.Find(CellKey::Make(task, "mppi", K));
        if (!a || !b) continue;
        const Comparison c = Compare(*a, *b);
        md << "| " << TaskName(task) << " | " << K << " | " << MethodName(m) << " | " << Ours(a) << " | " << Ours(b) << " | "
           << Pp(c.diff) << " | "
           << (c.t ? (c.t->t ? Fmt("%.2f", *c.t->t) : std::string("n/a")) + " (" + P(c.t->p_value) + ")" : std::string("-"))
           << " | " << c.mcnemar.b << "/" << c.mcnemar.c << " (" << P(c.mcnemar.p_value) << ") |\n";
      }
}

// Section 2: the variance ablation (paper Table 2) and the plan-call timings.
void WriteVarianceAblation(const OutcomeTable& t, const json& paper, const json& run, std::ostringstream& md) {
  md << "\n## 2. Variance ablation (paper Table 2)\n\n";
  md << "| method | PushT K=32 | K=64 | K=128 | Cube K=32 | K=64 | K=128 | ms per plan call, Cube K=128 (paper, RTX 5090) |\n"
        "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const std::string m : {"mppi", "mppi_warm", "prism_mppi"}) {
    md << "| " << MethodName(m);
    for (const auto& task : kTasks)
      for (int K : kKs) md << " | " << Both(t, paper, task, m, K);
    const CellOutcomes* c = t.Find(CellKey::Make("cube", m, 128));
    std::string paper_ms;
    if (paper.contains("ms_per_plan_cube_k128") && paper["ms_per_plan_cube_k128"].contains(m)) {
      const json& v = paper["ms_per_plan_cube_k128"][m];
      paper_ms = " (" + Fmt("%.1f", v[0].get<double>()) + " ± " + Fmt("%.1f", v[1].get<double>()) + ")";
    }
    md << " | " << (c && !c->ms_per_plan.empty() ? Fmt("%.1f", MedianOf(c->ms_per_plan)) : std::string("-")) << paper_ms << " |\n";
  }
  md << "\nms per plan call: the median over episodes of each episode's mean plan-call time, measured inside the "
        "workers on one CPU core each (encode + prior head + fusion + J iterations over K candidates).\n";
  if (run.contains("plan_bench") && !run["plan_bench"].empty()) {
    md << "\n`prism bench plan` on the shipped models in the same run (one core, 30 timed calls):\n\n"
          "| task | method | K | ms per plan call (median) | prior head + fusion (ms, median) | FLOP efficiency |\n"
          "| --- | --- | --- | --- | --- | --- |\n";
    for (const auto& [task, b] : run["plan_bench"].items())
      md << "| " << TaskName(task) << " | " << b.value("method", "?") << " | " << b.value("K", 0) << " | "
         << Fmt("%.1f", b.value("ms_per_plan_median", 0.0)) << " | " << Fmt("%.3f", b.value("ms_prior_and_fusion_median", 0.0))
         << " | " << Fmt("%.2f", b.value("flop_efficiency", 0.0)) << " |\n";
  }
}

// Section 3: frozen vs adaptive sigma (paper Table 3).
void WritePlannerAblation(const OutcomeTable& t, const json& paper, std::ostringstream& md) {
  md << "\n## 3. Planner ablation: frozen vs adaptive σ (paper Table 3)\n\n" << SuccessTable(t, paper, {"prism_cem", "prism_mppi"});
  md << "\n| task | K | PRISM-MPPI − PRISM-CEM | paired t (p) | McNemar (p) |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& task : kTasks)
    for (int K : kKs) {
      const CellOutcomes* a = t.Find(CellKey::Make(task, "prism_mppi", K));
      const CellOutcomes* b = t.Find(CellKey::Make(task, "prism_cem", K));
      if (!a || !b) continue;
      const Comparison c = Compare(*a, *b);
      md << "| " << TaskName(task) << " | " << K << " | " << Pp(c.diff) << " | "
         << (c.t ? (c.t->t ? Fmt("%.2f", *c.t->t) : std::string("n/a")) + " (" + P(c.t->p_value) + ")" : std::string("-")) << " | "
         << P(c.mcnemar.p_value) << " |\n";
    }
}

// Section 4: the prior-scale sweep at K = 128.
void WritePriorScaleSweep(const ReportInputs& in, const OutcomeTable& t, const json& paper, std::ostringstream& md, Report& rep) {
  md << "\n## 4. Prior-scale sweep, K = 128 (paper Appendix, Figure: asymptote)\n\n";
  std::set<double> scales;
  for (const auto& [k, c] : t.cells())
    if (k.method == "prism_mppi" && k.k == 128 && k.variant == "{}" && k.s) scales.insert(*k.s);
  if (scales.size() > 1) {
    md << "| s |";
    for (const auto& task : kTasks) md << " " << TaskName(task) << " |";
    md << "\n| --- |";
    for (size_t i = 0; i < kTasks.size(); ++i) md << " --- |";
    md << "\n";
    for (double s : scales) {
      md << "| " << Fmt("%g", s) << " |";
      for (const auto& task : kTasks) md << " " << Ours(t.Find(CellKey::Make(task, "prism_mppi", 128, s))) << " |";
      md << "\n";
    }
    md << "| vanilla MPPI (reference) |";
    for (const auto& task : kTasks) md << " " << Both(t, paper, task, "mppi", 128) << " |";
    md << "\n| BC-only (reference) |";
    for (const auto& task : kTasks) md << " " << Both(t, paper, task, "bc", 0) << " |";
    md << "\n\nThe paper: single peak near s ≈ 0.3–1; at s = 1e4 within ~2 points of vanilla (";
    for (const auto& task : kTasks) {
      const json p1e4 = paper.value("prior_scale_1e4", json::object()).value(task, json::object());
      if (task != kTasks.front()) md << ", ";
      md << TaskName(task) << " " << p1e4.value("prism_mppi", json("?")).dump() << " vs " << p1e4.value("mppi", json("?")).dump();
    }
    md << ").\n\n";
    for (const auto& task : kTasks) {
      PlotSpec p;
      p.title = TaskName(task) + ": PRISM-MPPI success against prior scale s (K = 128)";
      p.x_label = "prior scale s";
      p.log_x = true;
      PlotSeries s{"PRISM-MPPI", {}, {}, {}};
      for (double sc : scales) AddPoint(s, sc, t.Find(CellKey::Make(task, "prism_mppi", 128, sc)));
      if (s.x.empty()) continue;
      p.series.push_back(s);
      if (const CellOutcomes* c = t.Find(CellKey::Make(task, "mppi", 128))) p.references.push_back({"vanilla MPPI", c->Rate().mean});
      if (const CellOutcomes* c = t.Find(CellKey::Make(task, "bc", 0))) p.references.push_back({"BC-only", c->Rate().mean});
      const std::string file = in.plots_dir + "/success-vs-s-" + task + ".svg";
      rep.files[file] = RenderSvg(p);
      md << "![" << p.title << "](" << file << ")\n";
    }
  } else {
    md << "Not run (`prism reproduce --only prior_scale`).\n";
  }
}

// Section 5: the sigma-floor sweep.
void WriteSigmaFloorSweep(const OutcomeTable& t, std::ostringstream& md) {
  md << "\n## 5. σ-floor sweep (paper Appendix: robustness to the variance floor)\n\n";
  std::map<double, std::string> floors;  // floor -> the stored variant string that has it
  for (const auto& [k, c] : t.cells())
    if (auto f = FloorOf(k.variant)) floors.emplace(*f, k.variant);
  if (!floors.empty()) {
    md << "| σ floor | PushT PRISM-MPPI K=32 | PushT PRISM-CEM K=32 | PushT PRISM-MPPI K=128 | PushT PRISM-CEM K=128 "
          "| Cube PRISM-MPPI K=32 | Cube PRISM-CEM K=32 | Cube PRISM-MPPI K=128 | Cube PRISM-CEM K=128 |\n"
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& [f, v] : floors) {
      md << "| " << Fmt("%g", f);
      for (const auto& task : kTasks)
        for (int K : {32, 128})
          for (const std::string m : {"prism_mppi", "prism_cem"}) md << " | " << Ours(t.Find(CellKey::Make(task, m, K, 1.0, v)));
      md << " |\n";
    }
    md << "\nThe paper reports no numbers for this sweep, only that the low-budget PRISM-CEM collapse persists at every "
          "floor. Here: is PRISM-CEM below PRISM-MPPI at K = 32 at every floor?\n\n"
          "| σ floor | PushT MPPI − CEM, K=32 (p) | Cube MPPI − CEM, K=32 (p) |\n| --- | --- | --- |\n";
    for (const auto& [f, v] : floors) {
      md << "| " << Fmt("%g", f);
      for (const auto& task : kTasks) {
        const CellOutcomes* a = t.Find(CellKey::Make(task, "prism_mppi", 32, 1.0, v));
        const CellOutcomes* b = t.Find(CellKey::Make(task, "prism_cem", 32, 1.0, v));
        if (!a || !b) {
          md << " | -";
          continue;
        }
        const Comparison c = Compare(*a, *b);
        md << " | " << Pp(c.diff) << " (" << P(c.mcnemar.p_value) << ")";
      }
      md << " |\n";
    }
  } else {
    md << "Not run (`prism reproduce --only sigma_floor`).\n";
  }
}

// The paper's claims, each checked by its pre-declared rule.
std::vector<ClaimRow> CheckClaims(const ReportInputs& in, const OutcomeTable& t, const json& run) {
  const double a = in.alpha;
  std::vector<ClaimRow> claims;
  {
    std::vector<Check> c;
    for (const auto& task : kTasks)
      for (int K : kKs)
        c.push_back(RunCheck(t, TaskName(task) + " K=" + std::to_string(K), CellKey::Make(task, "prism_mppi", K), CellKey::Make(task, "mppi", K),
                             Rule::kBeats, a, in.within));
    claims.push_back(MakeClaim("PRISM-MPPI beats vanilla MPPI at every K on both tasks", c));
  }
  {
    std::vector<Check> c;
    for (const auto& task : kTasks)
      for (int K : kKs)
        c.push_back(RunCheck(t, TaskName(task) + " K=" + std::to_string(K), CellKey::Make(task, "prism_mppi", K),
                             CellKey::Make(task, "mppi_warm", K), Rule::kBeats, a, in.within));
    claims.push_back(MakeClaim("PRISM-MPPI beats warm-start MPPI (variance matters, not only the mean)", c));
  }
  {
    std::vector<Check> c;
    for (const auto& task : kTasks)
      c.push_back(RunCheck(t, TaskName(task) + " PRISM K=32 vs vanilla K=128", CellKey::Make(task, "prism_mppi", 32), CellKey::Make(task, "mppi", 128),
                           Rule::kAtLeast, a, in.within));
    claims.push_back(MakeClaim("PRISM-MPPI at K = 32 is at least vanilla MPPI at K = 128", c));
  }
  {
    std::vector<Check> c;
    for (const auto& task : kTasks) {
      c.push_back(RunCheck(t, TaskName(task) + " K=32 MPPI vs CEM", CellKey::Make(task, "prism_mppi", 32), CellKey::Make(task, "prism_cem", 32),
                           Rule::kBeats, a, in.within));
      c.push_back(RunCheck(t, TaskName(task) + " K=128 CEM vs MPPI", CellKey::Make(task, "prism_cem", 128), CellKey::Make(task, "prism_mppi", 128),
                           Rule::kAtLeast, a, in.within));
    }
    claims.push_back(MakeClaim("PRISM-CEM falls behind PRISM-MPPI at K = 32 and catches up at K = 128", c));
  }
  {
    std::vector<Check> c;
    for (const auto& task : kTasks)
      c.push_back(RunCheck(t, TaskName(task) + " s=1e4 vs vanilla", CellKey::Make(task, "prism_mppi", 128, 1e4), CellKey::Make(task, "mppi", 128),
                           Rule::kWithin, a, in.within));
    claims.push_back(MakeClaim("At s = 1e4 PRISM-MPPI is within a few points (" + Fmt("%.0f", 100 * in.within) +
                                   " pp) of vanilla MPPI (K = 128)",
                               c));
  }
  {
    std::vector<Check> c;
    for (const auto& task : kTasks)
      for (int K : kKs)
        c.push_back(RunCheck(t, TaskName(task) + " K=" + std::to_string(K), CellKey::Make(task, "prism_mppi", K), CellKey::Make(task, "bc", 0),
                             Rule::kBeats, a, in.within));
    claims.push_back(MakeClaim("BC-only (executing the prior mean) is below PRISM-MPPI", c));
  }
  if (HasDp(t)) {
    // The paper's two Diffusion Policy claims (Table 1 and the conclusion): DP collapses on multimodal PushT,
    // and matches PRISM-MPPI on unimodal Cube at K = 128.
    claims.push_back(MakeClaim("Diffusion Policy is below PRISM-MPPI on PushT",
                               {RunCheck(t, "PushT PRISM K=128 vs DP", CellKey::Make("pusht", "prism_mppi", 128),
                                         CellKey::Make("pusht", "dp", 0), Rule::kBeats, a, in.within)}));
    claims.push_back(MakeClaim("Diffusion Policy is comparable (within " + Fmt("%.0f", 100 * in.within) +
                                   " pp) to PRISM-MPPI on Cube at K = 128",
                               {RunCheck(t, "Cube DP vs PRISM K=128", CellKey::Make("cube", "dp", 0),
                                         CellKey::Make("cube", "prism_mppi", 128), Rule::kWithin, a, in.within)}));
  }
  {
    // Prior head + fusion time per plan call, from the episodes' own records (and the benchmark).
    ClaimRow r{"The prior head (and fusion) adds well under a millisecond per plan call", Verdict::kMissing, "", json::array(), {}};
    double worst = -1;
    for (const auto& task : kTasks) {
      const CellOutcomes* c = t.Find(CellKey::Make(task, "prism_mppi", 128));
      if (!c || c->prior_ms_per_plan.empty()) continue;
      const double med = Median(c->prior_ms_per_plan);
      worst = std::max(worst, med);
      r.per_task[task] = med < 0.5 ? Verdict::kHolds : med >= 1.0 ? Verdict::kFails : Verdict::kInconclusive;
      r.evidence += (r.evidence.empty() ? "" : "; ") + TaskName(task) + " K=128: " + Fmt("%.3f", med) +
                    " ms median over episodes (plan call " + Fmt("%.1f", Median(c->ms_per_plan)) + " ms)";
      r.comparisons.push_back({{"task", task}, {"prior_ms_per_plan_median", med}, {"ms_per_plan_median", Median(c->ms_per_plan)}});
    }
    if (run.contains("plan_bench"))
      for (const auto& [task, b] : run["plan_bench"].items()) {
        const double v = b.value("ms_prior_and_fusion_median", -1.0);
        if (v < 0) continue;
        worst = std::max(worst, v);
        r.evidence += "; bench " + TaskName(task) + ": " + Fmt("%.3f", v) + " ms";
      }
    if (worst >= 0) r.verdict = worst < 0.5 ? Verdict::kHolds : worst >= 1.0 ? Verdict::kFails : Verdict::kInconclusive;
    claims.push_back(r);
  }
  return claims;
}

// Section 6: the claims table (and rep.claims for the JSON).
void WriteClaims(const ReportInputs& in, const std::vector<ClaimRow>& claims, std::ostringstream& md, Report& rep) {
  const double a = in.alpha;
  md << "\n## 6. The paper's claims, checked\n\n"
        "Rules (α = "
     << Fmt("%g", a)
     << ", p from McNemar's exact test over matched episodes): *beats* holds if the difference is positive and "
        "significant, does not hold if it is zero or negative, else inconclusive; *at least* holds if the difference is "
        "≥ 0, does not hold if it is significantly negative; *within d* holds if the 90 % confidence interval of "
        "the paired difference lies inside ±d (an equivalence test at α = 0.05), does not hold if the 95 % interval "
        "lies entirely outside ±d; *well under a millisecond* means a median below 0.5 ms (1 ms or more does not hold). A claim made of several "
        "comparisons holds only if every one holds; the PushT and Cube columns apply the same rule to one task's "
        "comparisons.\n\n| claim | verdict | PushT | Cube | evidence |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& c : claims) {
    auto task_verdict = [&](const std::string& task) {
      auto it = c.per_task.find(task);
      return it == c.per_task.end() ? std::string("-") : VerdictName(it->second);
    };
    md << "| " << c.claim << " | **" << VerdictName(c.verdict) << "** | " << task_verdict("pusht") << " | " << task_verdict("cube")
       << " | " << c.evidence << " |\n";
    json per_task = json::object();
    for (const auto& [task, v] : c.per_task) per_task[task] = VerdictName(v);
    rep.claims.push_back({{"claim", c.claim}, {"verdict", VerdictName(c.verdict)}, {"per_task", per_task},
                          {"evidence", c.evidence}, {"comparisons", c.comparisons}});
  }
}

}  // namespace

Report BuildReproductionReport(const ReportInputs& in) {
  const OutcomeTable& t = *in.outcomes;
  const json paper = in.paper.is_object() ? in.paper : json::object();
  const json run = in.run.is_object() ? in.run : json::object();
  Report rep;
  std::ostringstream md;
  WriteHeader(t, run, md);
  WriteMainResult(in, t, paper, md, rep);
  WriteVarianceAblation(t, paper, run, md);
  WritePlannerAblation(t, paper, md);
  WritePriorScaleSweep(in, t, paper, md, rep);
  WriteSigmaFloorSweep(t, md);
  WriteClaims(in, CheckClaims(in, t, run), md, rep);
  if (!in.notes.empty()) md << "\n## 7. Reading these results\n\n(Written by hand in `" << in.plots_dir << "/notes.md`.)\n\n" << in.notes;
  rep.markdown = md.str();
  return rep;
}

}  // namespace prism::experiments
