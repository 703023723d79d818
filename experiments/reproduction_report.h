// docs/REPRODUCTION.md: the paper's tables with this project's numbers beside the paper's, the
// paired statistics against vanilla MPPI, the plots, and one verdict per claim of the paper.
//
// Everything is computed from an OutcomeTable (per-episode outcomes), so the document can be
// rebuilt from a saved outcomes file without re-running a sweep. Tables show mean +- std over
// seeds of the per-seed success rate, in percent. A table cell that was not run shows "-".
//
// Verdict rules (alpha = 0.05 by default; p is McNemar's exact test over matched episodes, which
// pairs the same start and goal across seeds; the paired t over seeds is shown beside it):
//   "A beats B"      holds if diff > 0 and p < alpha; does not hold if diff <= 0; else inconclusive.
//   "A at least B"   holds if diff >= 0; does not hold if diff < 0 and p < alpha; else inconclusive.
//   "A within d of B" holds if the 90 % confidence interval of the paired difference lies inside +-d
//                    (TOST at alpha = 0.05); does not hold if the 95 % interval lies outside +-d.
//   "well under a millisecond": median prior-head + fusion time < 0.5 ms holds, >= 1 ms does not.
// A claim made of several comparisons holds if all hold, does not hold if any does not hold.
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "common/results/outcomes.h"

namespace prism::experiments {

struct ReportInputs {
  const OutcomeTable* outcomes = nullptr;
  nlohmann::json paper;  // bench/paper-numbers.json
  // Provenance shown at the top: command, commit, date, wall_seconds, machine, models (task ->
  // digest), episodes (per seed), experiments (names run), plan_bench (task -> RunPlanBench JSON).
  nlohmann::json run;
  std::string plots_dir = "reproduction";  // where the SVGs go, relative to the document
  double alpha = 0.05;
  double within = 0.05;  // "a few points" for the s = 1e4 asymptote claim
  std::string notes;     // a hand-written interpretation, appended as the last section (empty: none)
  // The same suite under the other evaluation protocol (docs/protocols.md), shown beside the main
  // table; null: not shown. run["protocol"] names this run's protocol (absent: heldout).
  const OutcomeTable* other_protocol = nullptr;
  std::string other_protocol_name;  // "reference" or "heldout"
};

struct Report {
  std::string markdown;
  std::map<std::string, std::string> files;  // path relative to the document -> SVG text
  nlohmann::json claims = nlohmann::json::array();  // {claim, verdict, evidence, comparisons}
};

Report BuildReproductionReport(const ReportInputs& inputs);

}  // namespace prism::experiments
