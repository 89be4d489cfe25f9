-- Jobs, their results and energy metrics. Timestamps are UTC text
-- 'YYYY-MM-DDTHH:MM:SS.ffffffZ' (fixed width, so they sort and compare as text).

CREATE TABLE jobs (
    id                TEXT PRIMARY KEY NOT NULL,          -- UUID v7
    document          TEXT NOT NULL,                      -- canonical job JSON
    seed              INTEGER NOT NULL,
    planner           TEXT NOT NULL,
    idempotency_key   TEXT UNIQUE,
    body_hash         TEXT NOT NULL,                      -- sha256 of the canonical document
    state             TEXT NOT NULL CHECK (state IN ('queued','running','succeeded','failed','cancelled')),
    attempts          INTEGER NOT NULL DEFAULT 0,         -- times the job was claimed
    cancel_requested  INTEGER NOT NULL DEFAULT 0,
    lease_owner       TEXT,
    lease_expires_at  TEXT,
    heartbeat_at      TEXT,
    progress          TEXT,                               -- JSON Progress of the latest report
    failure_reason    TEXT,
    created_at        TEXT NOT NULL,
    started_at        TEXT,
    finished_at       TEXT,
    updated_at        TEXT NOT NULL
);
CREATE INDEX jobs_state_id ON jobs (state, id);
CREATE INDEX jobs_created ON jobs (created_at);

CREATE TABLE results (
    job_id      TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    plan        TEXT NOT NULL,                            -- JSON body of /plan
    created_at  TEXT NOT NULL
);

CREATE TABLE trajectories (
    job_id        TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    sample_count  INTEGER NOT NULL,
    duration_s    REAL NOT NULL,
    table_gzip    BLOB NOT NULL                           -- gzip of the TrajectoryTable JSON
);

CREATE TABLE histories (
    job_id   TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    history  TEXT NOT NULL                                -- JSON body of /history
);

CREATE TABLE energy_metrics (
    job_id       TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    finished_at  TEXT NOT NULL,
    planner      TEXT NOT NULL,
    total_j      REAL NOT NULL,
    arm_j        REAL NOT NULL,
    platform_j   REAL NOT NULL,
    benchmark_j  REAL,
    saving       REAL,                                    -- (benchmark - total) / benchmark
    duration_s   REAL NOT NULL                            -- wall-clock planning time
);
CREATE INDEX energy_metrics_finished ON energy_metrics (finished_at);

-- energy_dashboard: one row per succeeded job, for dashboards that read SQLite directly.
--   job_id, planner, finished_at, day (YYYY-MM-DD, UTC), total_j, arm_j, platform_j [J],
--   arm_fraction (arm_j / total_j, NULL when total is 0), benchmark_j [J] (NULL without a
--   benchmark), saving (fraction vs benchmark), planning_s (wall clock), attempts.
-- Example: SELECT day, count(*), sum(total_j), avg(saving) FROM energy_dashboard GROUP BY day;
CREATE VIEW energy_dashboard AS
SELECT e.job_id                         AS job_id,
       e.planner                        AS planner,
       e.finished_at                    AS finished_at,
       substr(e.finished_at, 1, 10)     AS day,
       e.total_j                        AS total_j,
       e.arm_j                          AS arm_j,
       e.platform_j                     AS platform_j,
       CASE WHEN e.total_j > 0 THEN e.arm_j / e.total_j END AS arm_fraction,
       e.benchmark_j                    AS benchmark_j,
       e.saving                         AS saving,
       e.duration_s                     AS planning_s,
       j.attempts                       AS attempts
FROM energy_metrics e JOIN jobs j ON j.id = e.job_id
WHERE j.state = 'succeeded';
