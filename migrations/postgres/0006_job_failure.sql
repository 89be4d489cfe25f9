-- Why a failed job got no plan, as a JSON object: {"type", "detail"} and, for planner
-- failures, the task (0-based tasks[i]), the blocking check, the amount and its unit.
-- NULL for jobs that did not fail (and for failures stored before this column existed).
ALTER TABLE jobs ADD COLUMN failure TEXT;
