-- How the time budget cut a succeeded job's plan short, as a JSON object: {"reason",
-- "stage", "budget_s", "clock", "used_s", "searches"}. NULL for plans that were not cut (and
-- for jobs stored before this column existed).
ALTER TABLE jobs ADD COLUMN truncated TEXT;
