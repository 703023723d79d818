#include "server/job_store.h"

#include <chrono>
#include <set>

#include <openssl/rand.h>

#include "common/contract/episode_record.h"
#include "common/contract/model_ref.h"
#include "server/migrations.h"

namespace prism::server {
namespace {

using nlohmann::json;

StatusOr<std::string> NewLeaseToken() {
  unsigned char bytes[16];
  if (RAND_bytes(bytes, sizeof bytes) != 1) return Internal("no randomness for a lease token (RAND_bytes failed)");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += hex[b >> 4];
    out += hex[b & 15];
  }
  return out;
}

json OptJson(const std::optional<int64_t>& v) { return v ? json(*v) : json(nullptr); }
json OptJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json OptJson(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }

constexpr const char* kReapSql =
    "UPDATE jobs SET "
    "  state = CASE WHEN attempts >= max_attempts THEN 'dead' ELSE 'queued' END,"
    "  not_before = ?1 + MIN(?2 << MIN(attempts - 1, 30), ?3),"
    "  errors = json_insert(errors, '$[#]', json_object('attempt', attempts, 'worker', worker, "
    "                        'error', 'lease expired', 'at', ?1)),"
    "  last_error = 'lease expired (worker ' || COALESCE(worker, '?') || ')',"
    "  lease_token = NULL, lease_expires = NULL,"
    "  finished_at = CASE WHEN attempts >= max_attempts THEN ?1 ELSE NULL END "
    "WHERE state = 'running' AND lease_expires <= ?1";

}  // namespace

const std::vector<std::string>& JobStates() {
  static const std::vector<std::string> states = {"queued", "running", "succeeded", "failed", "dead", "cancelled"};
  return states;
}

json ClaimedJob::ToJson(int64_t lease_ms) const {
  return {{"id", id},           {"sweep_id", sweep_id},          {"attempt", attempt},
          {"lease_token", lease_token}, {"lease_seconds", lease_ms / 1000.0}, {"spec", payload}};
}

json SweepSummary::ToJson() const {
  json counts = json::object();
  for (const auto& [k, v] : jobs_by_state) counts[k] = v;
  return {{"id", id},
          {"name", name},
          {"status", status},
          {"cells", cells},
          {"jobs", jobs_total},
          {"jobs_by_state", counts},
          {"episodes_total", episodes_total},
          {"episodes_done", episodes_done},
          {"progress", progress},
          {"eta_seconds", eta_seconds ? json(*eta_seconds) : json(nullptr)},
          {"model_digests", model_digests},
          {"created_at_ms", created_at_ms},
          {"cancelled_at_ms", OptJson(cancelled_at_ms)},
          {"spec", spec}};
}

json EpisodeRow::ToJson() const {
  json r = json::parse(record, nullptr, false);
  return {{"job", job_id},
          {"task", task},
          {"method", method},
          {"K", OptJson(k)},
          {"s", OptJson(s)},
          {"seed", seed},
          {"episode", episode},
          {"success", success},
          {"steps", steps},
          {"steps_to_success", OptJson(steps_to_success)},
          {"final_distance", final_distance},
          {"plan_calls", plan_calls},
          {"ms_per_plan", ms_per_plan},
          {"models_sha256", OptJson(models_sha256)},
          {"record", r.is_discarded() ? json(nullptr) : r}};
}

json JobRow::ToJson() const {
  json e = json::parse(errors, nullptr, false);
  return {{"id", id},
          {"task", task},
          {"method", method},
          {"K", OptJson(k)},
          {"s", OptJson(s)},
          {"seed", seed},
          {"first_episode", first_episode},
          {"episodes", episodes},
          {"state", state},
          {"attempts", attempts},
          {"max_attempts", max_attempts},
          {"worker", OptJson(worker)},
          {"last_error", OptJson(last_error)},
          {"errors", e.is_discarded() ? json::array() : e}};
}

StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& path, StoreOptions options) {
  PRISM_ASSIGN_OR_RETURN(auto db, Database::Open(path));
  PRISM_RETURN_IF_ERROR(ApplyMigrations(*db, EmbeddedMigrations()).status());
  return std::unique_ptr<JobStore>(new JobStore(std::move(db), std::move(options)));
}

int64_t JobStore::Now() const {
  if (options_.clock) return options_.clock();
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

StatusOr<CreateResult> JobStore::CreateSweep(const SweepPlan& plan, const std::optional<std::string>& key) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  if (key) {
    PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare("SELECT id, spec FROM sweeps WHERE idempotency_key = ?1"));
    q.Bind(1, *key);
    PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
    if (row) {
      if (q.Text(1) != plan.canonical_spec)
        return FailedPrecondition("Idempotency-Key '" + *key + "' was already used for sweep " +
                                  std::to_string(q.Int(0)) + " with a different spec; use a new key");
      return CreateResult{q.Int(0), false};
    }
  }
  {
    PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare("SELECT id FROM sweeps WHERE spec = ?1 ORDER BY id LIMIT 1"));
    q.Bind(1, plan.canonical_spec);
    PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
    if (row) return CreateResult{q.Int(0), false};
  }
  const int64_t now = Now();
  PRISM_ASSIGN_OR_RETURN(Statement ins, db_->Prepare(
      "INSERT INTO sweeps (name, spec, idempotency_key, cells, jobs_total, episodes_total, created_at) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"));
  ins.Bind(1, plan.name).Bind(2, plan.canonical_spec).Bind(3, key).Bind(4, plan.cells)
      .Bind(5, static_cast<int64_t>(plan.jobs.size())).Bind(6, plan.episodes_total).Bind(7, now);
  PRISM_RETURN_IF_ERROR(ins.Run());
  PRISM_ASSIGN_OR_RETURN(Statement last, db_->Prepare("SELECT last_insert_rowid()"));
  PRISM_ASSIGN_OR_RETURN(bool got, last.Step());
  if (!got) return Internal("no rowid after inserting a sweep");
  const int64_t id = last.Int(0);
  PRISM_ASSIGN_OR_RETURN(Statement job, db_->Prepare(
      "INSERT INTO jobs (sweep_id, task, method, k, s, seed, first_episode, episodes, payload, max_attempts, created_at) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)"));
  for (const contract::JobSpec& j : plan.jobs) {
    job.Reset();
    std::optional<int64_t> k;
    if (j.k) k = *j.k;
    job.Bind(1, id).Bind(2, j.task).Bind(3, std::string(MethodName(j.method))).Bind(4, k).Bind(5, j.s).Bind(6, j.seed)
        .Bind(7, j.first_episode).Bind(8, j.episodes).Bind(9, j.ToJson().dump()).Bind(10, plan.max_attempts).Bind(11, now);
    PRISM_RETURN_IF_ERROR(job.Run());
  }
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return CreateResult{id, true};
}

StatusOr<SweepSummary> JobStore::GetSweep(int64_t id) {
  std::lock_guard lock(mu_);
  return GetSweepLocked(id);
}

StatusOr<SweepSummary> JobStore::GetSweepLocked(int64_t id) {
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "SELECT name, spec, cells, jobs_total, episodes_total, created_at, cancelled_at FROM sweeps WHERE id = ?1"));
  q.Bind(1, id);
  PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
  if (!row) return NotFound("no sweep " + std::to_string(id));
  SweepSummary s;
  s.id = id;
  s.name = q.Text(0);
  s.spec = json::parse(q.Text(1), nullptr, false);
  s.cells = static_cast<int>(q.Int(2));
  s.jobs_total = q.Int(3);
  s.episodes_total = q.Int(4);
  s.created_at_ms = q.Int(5);
  s.cancelled_at_ms = q.OptInt(6);
  for (const auto& st : JobStates()) s.jobs_by_state[st] = 0;
  PRISM_ASSIGN_OR_RETURN(Statement c, db_->Prepare(
      "SELECT state, COUNT(*), SUM(episodes), MIN(started_at) FROM jobs WHERE sweep_id = ?1 GROUP BY state"));
  c.Bind(1, id);
  std::optional<int64_t> first_start;
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, c.Step());
    if (!r) break;
    const std::string state = c.Text(0);
    s.jobs_by_state[state] = c.Int(1);
    if (state == "succeeded") s.episodes_done = c.Int(2);
    if (auto t = c.OptInt(3); t && (!first_start || *t < *first_start)) first_start = t;
  }
  const auto& n = s.jobs_by_state;
  const int64_t active = n.at("queued") + n.at("running") + n.at("failed");
  if (s.cancelled_at_ms) s.status = "cancelled";
  else if (n.at("succeeded") == s.jobs_total) s.status = "succeeded";
  else if (active == 0) s.status = "failed";
  else if (first_start) s.status = "running";
  else s.status = "queued";
  s.progress = s.episodes_total ? static_cast<double>(s.episodes_done) / s.episodes_total : 1.0;
  if (s.status == "running" && first_start && s.episodes_done > 0) {
    const double elapsed = (Now() - *first_start) / 1000.0;
    const double rate = s.episodes_done / std::max(elapsed, 1e-3);
    s.eta_seconds = (s.episodes_total - s.episodes_done) / rate;
  }
  PRISM_ASSIGN_OR_RETURN(Statement d, db_->Prepare(
      "SELECT task, json_extract(run_info, '$.models.name'), json_extract(run_info, '$.models.sha256'), COUNT(*) FROM jobs "
      "WHERE sweep_id = ?1 AND state = 'succeeded' AND json_extract(run_info, '$.models.sha256') IS NOT NULL "
      "GROUP BY 1, 2, 3 ORDER BY 1, 2, 3"));
  d.Bind(1, id);
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, d.Step());
    if (!r) break;
    s.model_digests.push_back({{"task", d.Text(0)}, {"name", OptJson(d.OptText(1))}, {"sha256", d.Text(2)}, {"jobs", d.Int(3)}});
  }
  return s;
}

StatusOr<SweepPage> JobStore::ListSweeps(std::optional<int64_t> cursor, int limit) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare("SELECT id FROM sweeps WHERE id < ?1 ORDER BY id DESC LIMIT ?2"));
  q.Bind(1, cursor.value_or(INT64_MAX)).Bind(2, limit + 1);
  std::vector<int64_t> ids;
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, q.Step());
    if (!r) break;
    ids.push_back(q.Int(0));
  }
  SweepPage page;
  if (static_cast<int>(ids.size()) > limit) {
    ids.resize(limit);
    page.next = ids.back();
  }
  for (int64_t id : ids) {
    PRISM_ASSIGN_OR_RETURN(SweepSummary s, GetSweepLocked(id));
    page.sweeps.push_back(std::move(s));
  }
  return page;
}

StatusOr<SweepSummary> JobStore::CancelSweep(int64_t id) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  const int64_t now = Now();
  PRISM_ASSIGN_OR_RETURN(Statement s, db_->Prepare(
      "UPDATE sweeps SET cancelled_at = COALESCE(cancelled_at, ?2) WHERE id = ?1"));
  s.Bind(1, id).Bind(2, now);
  PRISM_RETURN_IF_ERROR(s.Run());
  if (db_->Changes() == 0) return NotFound("no sweep " + std::to_string(id));
  PRISM_ASSIGN_OR_RETURN(Statement j, db_->Prepare(
      "UPDATE jobs SET state = 'cancelled', lease_token = NULL, lease_expires = NULL, finished_at = ?2 "
      "WHERE sweep_id = ?1 AND state IN ('queued', 'running', 'failed')"));
  j.Bind(1, id).Bind(2, now);
  PRISM_RETURN_IF_ERROR(j.Run());
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return GetSweepLocked(id);
}

StatusOr<std::vector<EpisodeRow>> JobStore::SweepEpisodes(int64_t id) {
  std::lock_guard lock(mu_);
  PRISM_RETURN_IF_ERROR(GetSweepLocked(id).status());
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "SELECT j.id, j.task, j.method, j.k, j.s, j.seed, e.episode, e.success, e.steps, e.steps_to_success, "
      "       e.final_distance, e.plan_calls, e.ms_per_plan, e.record, json_extract(j.run_info, '$.models.sha256') "
      "FROM episodes e JOIN jobs j ON j.id = e.job_id WHERE j.sweep_id = ?1 "
      "ORDER BY j.task, j.method, j.k, j.s, j.seed, e.episode"));
  q.Bind(1, id);
  std::vector<EpisodeRow> rows;
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, q.Step());
    if (!r) break;
    EpisodeRow e;
    e.job_id = q.Int(0);
    e.task = q.Text(1);
    e.method = q.Text(2);
    e.k = q.OptInt(3);
    e.s = q.OptDouble(4);
    e.seed = q.Int(5);
    e.episode = static_cast<int>(q.Int(6));
    e.success = q.Int(7) != 0;
    e.steps = static_cast<int>(q.Int(8));
    e.steps_to_success = q.OptInt(9);
    e.final_distance = q.Double(10);
    e.plan_calls = static_cast<int>(q.Int(11));
    e.ms_per_plan = q.Double(12);
    e.record = q.Text(13);
    e.models_sha256 = q.OptText(14);
    rows.push_back(std::move(e));
  }
  return rows;
}

StatusOr<std::vector<JobRow>> JobStore::SweepJobs(int64_t id) {
  std::lock_guard lock(mu_);
  PRISM_RETURN_IF_ERROR(GetSweepLocked(id).status());
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "SELECT id, task, method, k, s, seed, first_episode, episodes, state, attempts, max_attempts, worker, "
      "       last_error, errors FROM jobs WHERE sweep_id = ?1 ORDER BY id"));
  q.Bind(1, id);
  std::vector<JobRow> rows;
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, q.Step());
    if (!r) break;
    JobRow j;
    j.id = q.Int(0);
    j.task = q.Text(1);
    j.method = q.Text(2);
    j.k = q.OptInt(3);
    j.s = q.OptDouble(4);
    j.seed = q.Int(5);
    j.first_episode = static_cast<int>(q.Int(6));
    j.episodes = static_cast<int>(q.Int(7));
    j.state = q.Text(8);
    j.attempts = static_cast<int>(q.Int(9));
    j.max_attempts = static_cast<int>(q.Int(10));
    if (!q.IsNull(11)) j.worker = q.Text(11);
    if (!q.IsNull(12)) j.last_error = q.Text(12);
    j.errors = q.Text(13);
    rows.push_back(std::move(j));
  }
  return rows;
}

StatusOr<int> JobStore::ReapLocked(int64_t now) {
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(kReapSql));
  q.Bind(1, now).Bind(2, options_.backoff_base_ms).Bind(3, options_.backoff_max_ms);
  PRISM_RETURN_IF_ERROR(q.Run());
  return static_cast<int>(db_->Changes());
}

StatusOr<int> JobStore::ReapExpired() {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  PRISM_ASSIGN_OR_RETURN(int n, ReapLocked(Now()));
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return n;
}

StatusOr<std::optional<ClaimedJob>> JobStore::Claim(const std::string& worker) {
  PRISM_ASSIGN_OR_RETURN(std::string token, NewLeaseToken());
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  const int64_t now = Now();
  PRISM_RETURN_IF_ERROR(ReapLocked(now).status());
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "UPDATE jobs SET state = 'running', attempts = attempts + 1, lease_token = ?1, lease_expires = ?2, "
      "  worker = ?3, started_at = COALESCE(started_at, ?4) "
      "WHERE id = (SELECT id FROM jobs WHERE state IN ('queued', 'failed') AND not_before <= ?4 ORDER BY id LIMIT 1) "
      "RETURNING id, sweep_id, attempts, payload"));
  q.Bind(1, token).Bind(2, now + options_.lease_ms).Bind(3, worker).Bind(4, now);
  PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
  std::optional<ClaimedJob> out;
  if (row) {
    ClaimedJob j;
    j.id = q.Int(0);
    j.sweep_id = q.Int(1);
    j.attempt = static_cast<int>(q.Int(2));
    j.lease_token = token;
    j.lease_expires_ms = now + options_.lease_ms;
    j.payload = json::parse(q.Text(3), nullptr, false);
    PRISM_RETURN_IF_ERROR(q.Run());
    out = std::move(j);
  }
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return out;
}

Status JobStore::CheckLease(int64_t id, const std::string& token, int* first_episode, int* episodes, int* attempts,
                            int* max_attempts) {
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "SELECT state, lease_token, first_episode, episodes, attempts, max_attempts FROM jobs WHERE id = ?1"));
  q.Bind(1, id);
  PRISM_ASSIGN_OR_RETURN(bool row, q.Step());
  if (!row) return NotFound("no job " + std::to_string(id));
  const std::string state = q.Text(0);
  if (state != "running")
    return FailedPrecondition("job " + std::to_string(id) + " is " + state +
                              ", not running: this lease is no longer valid (expired, cancelled or already finished)");
  if (q.IsNull(1) || q.Text(1) != token)
    return FailedPrecondition("stale lease token for job " + std::to_string(id) + ": the job was re-leased (attempt " +
                              std::to_string(q.Int(4)) + "); drop this result");
  if (first_episode) *first_episode = static_cast<int>(q.Int(2));
  if (episodes) *episodes = static_cast<int>(q.Int(3));
  if (attempts) *attempts = static_cast<int>(q.Int(4));
  if (max_attempts) *max_attempts = static_cast<int>(q.Int(5));
  return Status::Ok();
}

StatusOr<int64_t> JobStore::Heartbeat(int64_t id, const std::string& token) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  const int64_t now = Now();
  PRISM_RETURN_IF_ERROR(ReapLocked(now).status());
  PRISM_RETURN_IF_ERROR(CheckLease(id, token));
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare("UPDATE jobs SET lease_expires = ?2 WHERE id = ?1"));
  q.Bind(1, id).Bind(2, now + options_.lease_ms);
  PRISM_RETURN_IF_ERROR(q.Run());
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return now + options_.lease_ms;
}

StatusOr<int> JobStore::Complete(int64_t id, const std::string& token, const json& records, const json& run_info) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  const int64_t now = Now();
  PRISM_RETURN_IF_ERROR(ReapLocked(now).status());
  int first = 0, count = 0;
  PRISM_RETURN_IF_ERROR(CheckLease(id, token, &first, &count));
  if (!records.is_array() || static_cast<int>(records.size()) != count)
    return InvalidArgument("records must be an array of " + std::to_string(count) + " episode records (episodes " +
                           std::to_string(first) + " to " + std::to_string(first + count - 1) + "), got " +
                           (records.is_array() ? std::to_string(records.size()) + " records" : std::string(records.type_name())));
  std::set<int64_t> seen;
  std::vector<contract::EpisodeRecord> parsed;
  for (size_t i = 0; i < records.size(); ++i) {
    PRISM_ASSIGN_OR_RETURN(contract::EpisodeRecord r, contract::EpisodeRecord::FromJson(records[i], "records[" + std::to_string(i) + "]"));
    if (r.episode < first || r.episode >= first + count)
      return InvalidArgument("records[" + std::to_string(i) + "].episode = " + std::to_string(r.episode) +
                             " is outside this job's episodes [" + std::to_string(first) + ", " + std::to_string(first + count) + ")");
    if (!seen.insert(r.episode).second)
      return InvalidArgument("records[" + std::to_string(i) + "]: episode " + std::to_string(r.episode) + " appears twice");
    parsed.push_back(r);
  }
  if (!run_info.is_object() && !run_info.is_null())
    return InvalidArgument("run must be an object, got " + std::string(run_info.type_name()));
  if (run_info.is_object() && run_info.contains("models") && !run_info["models"].is_null()) {
    auto digest = contract::ModelSetDigest::FromJson(run_info["models"]);
    if (!digest.ok()) return InvalidArgument("run.models: " + digest.status().message());
  }
  PRISM_ASSIGN_OR_RETURN(Statement ins, db_->Prepare(
      "INSERT INTO episodes (job_id, episode, success, steps, steps_to_success, final_distance, plan_calls, ms_per_plan, record) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)"));
  for (const contract::EpisodeRecord& r : parsed) {
    ins.Reset();
    std::optional<int64_t> sts;
    if (r.steps_to_success >= 0) sts = r.steps_to_success;
    ins.Bind(1, id).Bind(2, int64_t{r.episode}).Bind(3, r.success ? 1 : 0).Bind(4, int64_t{r.steps}).Bind(5, sts)
        .Bind(6, r.final_distance).Bind(7, int64_t{r.plan_calls}).Bind(8, r.ms_per_plan).Bind(9, r.ToJson().dump());
    PRISM_RETURN_IF_ERROR(ins.Run());
  }
  PRISM_ASSIGN_OR_RETURN(Statement up, db_->Prepare(
      "UPDATE jobs SET state = 'succeeded', finished_at = ?2, lease_token = NULL, lease_expires = NULL, run_info = ?3 "
      "WHERE id = ?1"));
  up.Bind(1, id).Bind(2, now).Bind(3, run_info.dump());
  PRISM_RETURN_IF_ERROR(up.Run());
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return count;
}

StatusOr<std::string> JobStore::Fail(int64_t id, const std::string& token, const std::string& error) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  const int64_t now = Now();
  PRISM_RETURN_IF_ERROR(ReapLocked(now).status());
  int attempts = 0, max_attempts = 0;
  PRISM_RETURN_IF_ERROR(CheckLease(id, token, nullptr, nullptr, &attempts, &max_attempts));
  const std::string state = attempts >= max_attempts ? "dead" : "failed";
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "UPDATE jobs SET state = ?2, not_before = ?3 + MIN(?4 << MIN(attempts - 1, 30), ?5), last_error = ?6, "
      "  errors = json_insert(errors, '$[#]', json_object('attempt', attempts, 'worker', worker, 'error', ?6, 'at', ?3)), "
      "  lease_token = NULL, lease_expires = NULL, finished_at = CASE WHEN ?2 = 'dead' THEN ?3 ELSE NULL END "
      "WHERE id = ?1"));
  q.Bind(1, id).Bind(2, state).Bind(3, now).Bind(4, options_.backoff_base_ms).Bind(5, options_.backoff_max_ms).Bind(6, error);
  PRISM_RETURN_IF_ERROR(q.Run());
  PRISM_RETURN_IF_ERROR(tx->Commit());
  return state;
}

Status JobStore::Release(int64_t id, const std::string& token) {
  std::lock_guard lock(mu_);
  PRISM_ASSIGN_OR_RETURN(auto tx, Transaction::Begin(*db_));
  PRISM_RETURN_IF_ERROR(ReapLocked(Now()).status());
  PRISM_RETURN_IF_ERROR(CheckLease(id, token));
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare(
      "UPDATE jobs SET state = 'queued', attempts = attempts - 1, not_before = 0, lease_token = NULL, "
      "  lease_expires = NULL WHERE id = ?1"));
  q.Bind(1, id);
  PRISM_RETURN_IF_ERROR(q.Run());
  return tx->Commit();
}

StatusOr<std::map<std::string, int64_t>> JobStore::JobCountsByState() {
  std::lock_guard lock(mu_);
  std::map<std::string, int64_t> out;
  for (const auto& s : JobStates()) out[s] = 0;
  PRISM_ASSIGN_OR_RETURN(Statement q, db_->Prepare("SELECT state, COUNT(*) FROM jobs GROUP BY state"));
  for (;;) {
    PRISM_ASSIGN_OR_RETURN(bool r, q.Step());
    if (!r) break;
    out[q.Text(0)] = q.Int(1);
  }
  return out;
}

}  // namespace prism::server
