#include "experiments/sweep_runner.h"

#include <chrono>
#include <thread>

#include "common/util/progress.h"

namespace prism::experiments {

using nlohmann::json;

namespace {

// The first dead job's error, for a failed sweep's message.
std::string DeadJobError(SweepClient& client, int64_t id) {
  auto jobs = client.Jobs(id);
  if (!jobs.ok()) return "(jobs unavailable: " + jobs.status().message() + ")";
  for (const auto& j : *jobs)
    if (j.value("state", "") == "dead")
      return "job " + std::to_string(j.value("id", 0)) + " (" + j.value("task", "") + " " + j.value("method", "") +
             "): " + (j.contains("last_error") && j["last_error"].is_string() ? j["last_error"].get<std::string>() : "?");
  return "no dead job found";
}

}  // namespace

StatusOr<SweepsDone> RunSweeps(SweepClient& client, const std::vector<SweepRun>& runs, const WaitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepsDone done;
  std::vector<int64_t> ids;
  for (const SweepRun& r : runs) {
    auto summary = client.Submit(r.spec);
    if (!summary.ok())
      return Status(summary.status().code(), "sweep '" + r.spec.value("name", "?") + "': " + summary.status().message());
    ids.push_back((*summary)["id"].get<int64_t>());
    done.sweeps.push_back({{"id", ids.back()}, {"name", r.spec.value("name", "")}, {"created", (*summary).value("created", true)},
                           {"episodes", (*summary).value("episodes_total", 0)},
                           {"cells", (*summary).value("cells", 0)}});
  }
  long total = 0;
  for (const auto& s : done.sweeps) total += s["episodes"].get<long>();
  {
    ProgressBar bar("sweeps", total, o.progress);
    while (true) {
      long finished = 0;
      int sweeps_done = 0;
      for (size_t i = 0; i < ids.size(); ++i) {
        PRISM_ASSIGN_OR_RETURN(json s, client.Summary(ids[i]));
        const std::string status = s.value("status", "");
        if (status == "failed")
          return FailedPrecondition("sweep " + std::to_string(ids[i]) + " ('" + s.value("name", "") +
                                    "') failed: " + DeadJobError(client, ids[i]));
        if (status == "cancelled")
          return FailedPrecondition("sweep " + std::to_string(ids[i]) + " ('" + s.value("name", "") + "') was cancelled");
        finished += s.value("episodes_done", 0L);
        sweeps_done += status == "succeeded";
      }
      bar.Update(finished, std::to_string(sweeps_done) + "/" + std::to_string(ids.size()) + " sweeps");
      if (sweeps_done == static_cast<int>(ids.size())) break;
      const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (o.timeout_s > 0 && waited > o.timeout_s)
        return Status(StatusCode::kUnavailable, "gave up waiting after " + std::to_string(static_cast<int>(waited)) +
                                                    " s with " + std::to_string(finished) + "/" + std::to_string(total) +
                                                    " episodes done (are workers running?)");
      std::this_thread::sleep_for(std::chrono::milliseconds(o.poll_ms));
    }
    bar.Finish();
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    PRISM_ASSIGN_OR_RETURN(json eps, client.Episodes(ids[i]));
    for (const auto& row : eps) PRISM_RETURN_IF_ERROR(done.outcomes.AddEpisode(row, runs[i].variant));
  }
  done.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return done;
}

}  // namespace prism::experiments
