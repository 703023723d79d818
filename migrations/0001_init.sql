-- 0001: sweeps, their jobs, and per-episode results.
-- Times are Unix milliseconds (INTEGER). JSON columns hold text written by the server.

CREATE TABLE sweeps (
  id              INTEGER PRIMARY KEY AUTOINCREMENT,
  name            TEXT    NOT NULL,
  spec            TEXT    NOT NULL,          -- canonical JSON of the submitted spec (sorted keys)
  idempotency_key TEXT    UNIQUE,            -- the Idempotency-Key header, when one was sent
  cells           INTEGER NOT NULL,
  jobs_total      INTEGER NOT NULL,
  episodes_total  INTEGER NOT NULL,
  created_at      INTEGER NOT NULL,
  cancelled_at    INTEGER
);
CREATE INDEX sweeps_by_spec ON sweeps(spec);

CREATE TABLE jobs (
  id            INTEGER PRIMARY KEY AUTOINCREMENT,
  sweep_id      INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
  task          TEXT    NOT NULL,
  method        TEXT    NOT NULL,
  k             INTEGER,                      -- NULL where K is meaningless (bc)
  s             REAL,                         -- NULL where s is meaningless (no prior)
  seed          INTEGER NOT NULL,
  first_episode INTEGER NOT NULL,
  episodes      INTEGER NOT NULL CHECK (episodes >= 1),
  payload       TEXT    NOT NULL,             -- what a worker needs to run it (JSON)
  state         TEXT    NOT NULL DEFAULT 'queued'
                CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'dead', 'cancelled')),
  attempts      INTEGER NOT NULL DEFAULT 0,   -- claims so far
  max_attempts  INTEGER NOT NULL CHECK (max_attempts >= 1),
  not_before    INTEGER NOT NULL DEFAULT 0,   -- retry back-off: not claimable before this time
  lease_token   TEXT,
  lease_expires INTEGER,
  worker        TEXT,
  last_error    TEXT,
  errors        TEXT    NOT NULL DEFAULT '[]', -- every attempt's error, oldest first (JSON array)
  run_info      TEXT,                          -- the completing worker's eval set, protocol, threads (JSON)
  created_at    INTEGER NOT NULL,
  started_at    INTEGER,
  finished_at   INTEGER
);
CREATE INDEX jobs_by_sweep ON jobs(sweep_id, state);
CREATE INDEX jobs_claimable ON jobs(id) WHERE state IN ('queued', 'failed');
CREATE INDEX jobs_leased ON jobs(lease_expires) WHERE state = 'running';

-- One row per episode of a job: a retried job can never double-count.
CREATE TABLE episodes (
  job_id           INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  episode          INTEGER NOT NULL,
  success          INTEGER NOT NULL CHECK (success IN (0, 1)),
  steps            INTEGER NOT NULL,
  steps_to_success INTEGER,
  final_distance   REAL    NOT NULL,
  plan_calls       INTEGER NOT NULL,
  ms_per_plan      REAL    NOT NULL,
  record           TEXT    NOT NULL,         -- the worker's full EpisodeRecord JSON
  PRIMARY KEY (job_id, episode)
) WITHOUT ROWID;
