//! Submitting a job: idempotency keys, the queue's capacity and the insert, inside a write
//! transaction shared by single submissions and group commits.

use super::begin_write::BeginWrite;
use super::error::StoreResult;
use super::records::{JOB_COLUMNS, JobRecord, JobRow, corrupt};
use super::timestamp::now_text;
use crate::store::JobId;

/// A validated job to insert.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: JobId,
    /// The canonical job document, as validated on submission.
    pub document: std::sync::Arc<str>,
    pub seed: u64,
    pub planner: String,
    pub idempotency_key: Option<String>,
    /// Hash of the canonical document, compared on idempotent replays.
    pub body_hash: String,
    /// Name of the submitting token (None when access control is off).
    pub owner: Option<String>,
}

/// What [`Store::submit_job`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum SubmitOutcome {
    Created(JobRecord),
    /// Same idempotency key and body as an earlier job: that job.
    Replayed(JobRecord),
    /// Same idempotency key as `existing`, different body.
    KeyConflict {
        existing: JobId,
    },
    /// The idempotency key was used by another owner (whose job is not disclosed).
    KeyOfAnotherOwner,
    /// `depth` jobs are queued, the capacity.
    QueueFull {
        depth: u64,
    },
}

/// `StoreResult<SubmitOutcome>` of submitting `$job` (a `&NewJob`) with queue capacity
/// `$capacity` inside the open write transaction `$tx`: an idempotent replay or conflict, a
/// full queue, or the insert. Shared by single submissions and group commits.
macro_rules! submit_in_tx {
    ($tx:ident, $job:expr, $capacity:expr) => {{
        let job: &NewJob = $job;
        let capacity: u64 = $capacity;
        let outcome: StoreResult<SubmitOutcome> = async {
            if let Some(key) = &job.idempotency_key {
                let known: Option<(String, String)> =
                    sqlx::query_as("SELECT id, body_hash FROM jobs WHERE idempotency_key = $1")
                        .bind(key)
                        .fetch_optional(&mut *$tx)
                        .await?;
                if let Some((id, hash)) = known {
                    let id: JobId = id.parse().map_err(corrupt)?;
                    let record = fetch_job!(&mut *$tx, id, "")?.ok_or_else(|| corrupt(id))?;
                    if record.owner != job.owner {
                        return Ok(SubmitOutcome::KeyOfAnotherOwner);
                    }
                    if hash != job.body_hash {
                        return Ok(SubmitOutcome::KeyConflict { existing: id });
                    }
                    return Ok(SubmitOutcome::Replayed(record));
                }
            }
            let depth: i64 = sqlx::query_scalar("SELECT count(*) FROM jobs WHERE state = 'queued'")
                .fetch_one(&mut *$tx)
                .await?;
            if depth as u64 >= capacity {
                return Ok(SubmitOutcome::QueueFull {
                    depth: depth as u64,
                });
            }
            let now = now_text();
            sqlx::query(
                "INSERT INTO jobs (id, document, seed, planner, idempotency_key, body_hash, \
                 state, created_at, updated_at, owner) \
                 VALUES ($1, $2, $3, $4, $5, $6, 'queued', $7, $7, $8)",
            )
            .bind(job.id.to_string())
            .bind(&*job.document)
            // u64 seeds are stored bit for bit in the signed 64-bit integer column.
            .bind(job.seed as i64)
            .bind(&job.planner)
            .bind(&job.idempotency_key)
            .bind(&job.body_hash)
            .bind(&now)
            .bind(&job.owner)
            .execute(&mut *$tx)
            .await?;
            let record = fetch_job!(&mut *$tx, job.id, "")?.ok_or_else(|| corrupt(job.id))?;
            Ok(SubmitOutcome::Created(record))
        }
        .await;
        outcome
    }};
}

/// Submit `batch` (job, queue capacity) in one SQLite write transaction: one sync for all.
/// Jobs are handled in order, so a later job sees the earlier ones (idempotency keys, depth).
/// Any error rolls the whole batch back.
pub(super) async fn commit_batch(
    writer: &sqlx::SqlitePool,
    batch: &[(&NewJob, u64)],
) -> StoreResult<Vec<SubmitOutcome>> {
    let mut tx = writer.begin_write().await?;
    let mut outcomes = Vec::with_capacity(batch.len());
    for (job, capacity) in batch {
        outcomes.push(submit_in_tx!(tx, job, *capacity)?);
    }
    tx.commit().await?;
    Ok(outcomes)
}
