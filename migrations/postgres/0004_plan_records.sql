-- One record per succeeded job: gzip of the JSON {"job": canonical job document,
-- "result": plan result (plan with its samples, convergence histories, benchmark plan)}.
-- Every download (plan, history, trajectory layouts, plots, VDA 5050 order) is rendered from
-- it. Results stored by earlier versions (tables results, trajectories, histories, artifacts)
-- are converted into records when the store opens, and those tables are then dropped.
CREATE TABLE plan_records (
    job_id       TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    record_gzip  BYTEA NOT NULL,
    created_at   TEXT NOT NULL
);
