// Runs one job's episodes in-process with RunEvaluation.
//
// The job's episodes [first_episode, first_episode + episodes) of its seed run in
// one RunEvaluation call on `threads` threads (so each job makes its tasks and
// planners once, not once per episode; Cube's GL contexts are recycled across jobs,
// common/tasks/cube/cube_renderer.h); `interrupt` is checked before
// each episode starts and stops the job early when it is set. Episode i of seed s
// always gets EvalOptions.seed = s and index i, so records are identical for any
// thread count, worker or retry.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"
#include "worker/eval_assets.h"

namespace prism::worker {

struct JobOutput {
  nlohmann::json records = nlohmann::json::array();  // EpisodeRecord::ToJson per episode, in order
  nlohmann::json run;                                // eval set, protocol, threads, commit, seconds
};

// `payload` is the job as the server stored it (common/contract/job_spec.h); one that does not
// parse is InvalidArgument with the parser's message, and the worker fails the job with it. The
// output's run info names the model set and the SHA-256 digests of the files the episodes used.
// Returns kUnavailable "interrupted" when `interrupt()` became true mid-job.
StatusOr<JobOutput> RunJob(const nlohmann::json& payload, EvalAssets& assets, int threads,
                           const std::function<bool()>& interrupt);

}  // namespace prism::worker
