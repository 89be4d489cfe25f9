-- Times a draining service put the job, while it ran, back in the queue. `attempts` still
-- counts every claim (and stays the lease's fencing token); only `attempts - drain_requeues`
-- claims, those that crashed or whose lease expired, count toward --max-attempts.
ALTER TABLE jobs ADD COLUMN drain_requeues BIGINT NOT NULL DEFAULT 0;
