-- Files kept with a succeeded job's result (plots, exports), served by name; gzip-compressed.
CREATE TABLE artifacts (
    job_id      TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name        TEXT NOT NULL,
    media_type  TEXT NOT NULL,
    body_gzip   BLOB NOT NULL,
    PRIMARY KEY (job_id, name)
);
