// JobStore: sweeps, jobs and per-episode results in SQLite; the queue's
// reliability contract lives here.
//
// Job states: queued -> running -> succeeded, or running -> failed (will retry
// after a back-off) / dead (out of attempts), or -> cancelled with its sweep.
//   * Claim is one UPDATE ... WHERE id = (SELECT ... LIMIT 1) RETURNING: two
//     claimers can never get the same job. It counts an attempt and issues a
//     fresh random lease token valid until now + lease.
//   * Heartbeat, Complete, Fail and Release need the current lease token; a
//     stale token (the lease expired and the job was re-leased, or the sweep was
//     cancelled) gets FailedPrecondition (HTTP 409) and changes nothing.
//   * Expired leases are reaped at the start of every queue operation (and by
//     the server's timer): the job goes back to the queue, or is dead when it
//     has used max_attempts; each attempt's error is kept.
//   * Back-off before retry attempt n+1: min(backoff_base * 2^(n-1), backoff_max).
//   * Results are rows keyed by (job, episode), written in the same transaction
//     that marks the job succeeded, so a job's episodes are counted exactly once.
// Every write is a BEGIN IMMEDIATE transaction; every statement is prepared
// with bound parameters. Thread-safe (one connection behind a mutex).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/sqlite_db.h"
#include "server/sweep_spec.h"

namespace prism::server {

struct StoreOptions {
  int64_t lease_ms = 60000;
  int64_t backoff_base_ms = 5000;
  int64_t backoff_max_ms = 300000;
  std::function<int64_t()> clock;  // Unix milliseconds; the system clock when empty (tests inject one)
};

struct CreateResult {
  int64_t id = 0;
  bool created = false;  // false: an existing sweep (same Idempotency-Key or identical spec)
};

struct ClaimedJob {
  int64_t id = 0;
  int64_t sweep_id = 0;
  int attempt = 0;
  std::string lease_token;
  int64_t lease_expires_ms = 0;
  nlohmann::json payload;
  nlohmann::json ToJson(int64_t lease_ms) const;
};

struct SweepSummary {
  int64_t id = 0;
  std::string name;
  std::string status;  // queued, running, succeeded, failed, cancelled
  nlohmann::json spec;
  int cells = 0;
  int64_t jobs_total = 0, episodes_total = 0, episodes_done = 0;
  std::map<std::string, int64_t> jobs_by_state;  // every state, zeros included
  int64_t created_at_ms = 0;
  std::optional<int64_t> cancelled_at_ms;
  double progress = 0;                // episodes done / total, in [0, 1]
  std::optional<double> eta_seconds;  // from the rate since the first claim; absent before any progress
  // The model sets the succeeded jobs reported ({"task", "name", "sha256", "jobs"}), by task, name, digest.
  nlohmann::json model_digests = nlohmann::json::array();
  nlohmann::json ToJson() const;
};

struct SweepPage {
  std::vector<SweepSummary> sweeps;
  std::optional<int64_t> next;  // pass as ?cursor= for the next (older) page
};

// One stored episode with its cell and seed.
struct EpisodeRow {
  int64_t job_id = 0;
  std::string task, method;
  std::optional<int64_t> k;
  std::optional<double> s;
  int64_t seed = 0;
  int episode = 0;
  bool success = false;
  int steps = 0;
  std::optional<int64_t> steps_to_success;
  double final_distance = 0;
  int plan_calls = 0;
  double ms_per_plan = 0;
  std::optional<std::string> models_sha256;  // the model-set digest the job reported (none for oracles)
  std::string record;  // the worker's JSON
  nlohmann::json ToJson() const;
};

struct JobRow {
  int64_t id = 0;
  std::string task, method, state;
  std::optional<int64_t> k;
  std::optional<double> s;
  int64_t seed = 0;
  int first_episode = 0, episodes = 0, attempts = 0, max_attempts = 0;
  std::optional<std::string> worker, last_error;
  std::string errors;  // JSON array
  nlohmann::json ToJson() const;
};

class JobStore {
 public:
  // Opens the database and applies the embedded migrations.
  static StatusOr<std::unique_ptr<JobStore>> Open(const std::string& path, StoreOptions options);

  StatusOr<CreateResult> CreateSweep(const SweepPlan& plan, const std::optional<std::string>& idempotency_key);
  StatusOr<SweepSummary> GetSweep(int64_t id);
  StatusOr<SweepPage> ListSweeps(std::optional<int64_t> cursor, int limit);
  StatusOr<SweepSummary> CancelSweep(int64_t id);
  StatusOr<std::vector<EpisodeRow>> SweepEpisodes(int64_t id);
  StatusOr<std::vector<JobRow>> SweepJobs(int64_t id);

  // Nothing claimable: an empty optional.
  StatusOr<std::optional<ClaimedJob>> Claim(const std::string& worker);
  // Returns the new expiry (Unix ms).
  StatusOr<int64_t> Heartbeat(int64_t job_id, const std::string& lease_token);
  // `records`: one EpisodeRecord JSON per episode of the job. Returns the episodes stored.
  StatusOr<int> Complete(int64_t job_id, const std::string& lease_token, const nlohmann::json& records,
                         const nlohmann::json& run_info);
  // Returns the job's new state (failed or dead).
  StatusOr<std::string> Fail(int64_t job_id, const std::string& lease_token, const std::string& error);
  // Gives the job back without using an attempt (a worker shutting down).
  Status Release(int64_t job_id, const std::string& lease_token);

  // Returns expired leases to the queue; the number reaped.
  StatusOr<int> ReapExpired();
  StatusOr<std::map<std::string, int64_t>> JobCountsByState();

  const StoreOptions& options() const { return options_; }

 private:
  JobStore(std::unique_ptr<Database> db, StoreOptions options) : db_(std::move(db)), options_(std::move(options)) {}
  int64_t Now() const;
  StatusOr<int> ReapLocked(int64_t now);
  StatusOr<SweepSummary> GetSweepLocked(int64_t id);
  // Checks that job `id` is running under `token`; explains a mismatch.
  Status CheckLease(int64_t id, const std::string& token, int* first_episode = nullptr, int* episodes = nullptr,
                    int* attempts = nullptr, int* max_attempts = nullptr);

  std::mutex mu_;
  std::unique_ptr<Database> db_;
  StoreOptions options_;
};

// The job states, in display order.
const std::vector<std::string>& JobStates();

}  // namespace prism::server
