// Submits a set of sweeps, waits for all of them with one progress bar, and pools their episodes
// into an OutcomeTable. Shared by `prism reproduce` and `prism nightly`.
//
// All sweeps are submitted first, so workers can pull from all of them at once. A sweep that
// ends "failed" (a job ran out of attempts) or "cancelled" stops the wait with an error that
// quotes the dead job's last error; nothing is half-reported.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"
#include "common/results/outcomes.h"
#include "experiments/sweep_client.h"

namespace prism::experiments {

struct SweepRun {
  nlohmann::json spec;           // the POST /v1/sweeps body
  std::string variant = "{}";    // the cell variant its episodes are filed under
};

struct WaitOptions {
  bool progress = true;  // a progress bar on stderr
  int poll_ms = 1000;
  double timeout_s = 0;  // 0: wait as long as it takes
};

struct SweepsDone {
  OutcomeTable outcomes;
  nlohmann::json sweeps = nlohmann::json::array();  // per sweep: id, name, created, episodes
  double seconds = 0;                                // submit to last result
};

StatusOr<SweepsDone> RunSweeps(SweepClient& client, const std::vector<SweepRun>& runs, const WaitOptions& options);

}  // namespace prism::experiments
