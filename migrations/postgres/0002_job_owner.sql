-- The name of the token that submitted a job (access control); NULL for jobs submitted while
-- access control was off. A `submit` token sees only the jobs it owns.
ALTER TABLE jobs ADD COLUMN owner TEXT;
CREATE INDEX jobs_owner_id ON jobs (owner, id);
