//! The `jobs` table: submission (with idempotency and queue capacity), lookup, listing and
//! cancellation. The queue side (claim, lease, results) is in `queue.rs`.

use super::backend::BeginWrite;
use super::{Store, StoreError, StoreResult, now_text};
use crate::planning::Progress;
use crate::store::JobId;
use serde::{Deserialize, Serialize};
use sqlx::QueryBuilder;

/// Life-cycle state of a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum JobState {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobState {
    pub const ALL: [JobState; 5] = [
        Self::Queued,
        Self::Running,
        Self::Succeeded,
        Self::Failed,
        Self::Cancelled,
    ];
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Succeeded => "succeeded",
            Self::Failed => "failed",
            Self::Cancelled => "cancelled",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|st| st.as_str() == s)
    }
    /// Succeeded, failed or cancelled: the job will not change any more.
    pub fn is_terminal(self) -> bool {
        matches!(self, Self::Succeeded | Self::Failed | Self::Cancelled)
    }
}

/// A job as stored (without its document).
#[derive(Debug, Clone, PartialEq)]
pub struct JobRecord {
    pub id: JobId,
    pub state: JobState,
    pub planner: String,
    pub seed: u64,
    pub attempts: u32,
    pub cancel_requested: bool,
    pub progress: Option<Progress>,
    pub failure_reason: Option<String>,
    /// The structured failure of a failed job: `{"type", "detail", ...}`.
    pub failure: Option<serde_json::Value>,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub updated_at: String,
    /// Name of the token that submitted the job; None when access control was off.
    pub owner: Option<String>,
    /// How the time budget cut a succeeded job's plan short, if it did.
    pub truncated: Option<serde_json::Value>,
}

#[derive(sqlx::FromRow)]
pub(super) struct JobRow {
    id: String,
    state: String,
    planner: String,
    seed: i64,
    attempts: i64,
    cancel_requested: bool,
    progress: Option<String>,
    failure_reason: Option<String>,
    failure: Option<String>,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    updated_at: String,
    owner: Option<String>,
    truncated: Option<String>,
}

pub(super) const JOB_COLUMNS: &str = "id, state, planner, seed, attempts, cancel_requested, \
     progress, failure_reason, failure, created_at, started_at, finished_at, updated_at, owner, \
     truncated";

fn corrupt(detail: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        table: "jobs",
        detail: detail.to_string(),
    }
}

impl TryFrom<JobRow> for JobRecord {
    type Error = StoreError;
    fn try_from(r: JobRow) -> StoreResult<Self> {
        Ok(JobRecord {
            id: r.id.parse().map_err(corrupt)?,
            state: JobState::parse(&r.state).ok_or_else(|| corrupt(&r.state))?,
            planner: r.planner,
            // u64 seeds are stored bit for bit in SQLite's signed 64-bit INTEGER.
            seed: r.seed as u64,
            attempts: u32::try_from(r.attempts).map_err(corrupt)?,
            cancel_requested: r.cancel_requested,
            progress: match r.progress {
                Some(p) => Some(serde_json::from_str(&p).map_err(corrupt)?),
                None => None,
            },
            failure_reason: r.failure_reason,
            failure: match r.failure {
                Some(f) => Some(serde_json::from_str(&f).map_err(corrupt)?),
                None => None,
            },
            created_at: r.created_at,
            started_at: r.started_at,
            finished_at: r.finished_at,
            updated_at: r.updated_at,
            owner: r.owner,
            truncated: match r.truncated {
                Some(t) => Some(serde_json::from_str(&t).map_err(corrupt)?),
                None => None,
            },
        })
    }
}

/// A validated job to insert.
#[derive(Debug, Clone)]
pub struct NewJob {
    pub id: JobId,
    pub document: serde_json::Value,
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

/// Filters and cursor of `GET /v1/jobs`; newest first.
#[derive(Debug, Clone, Default)]
pub struct JobFilter {
    pub state: Option<JobState>,
    pub created_after: Option<String>,
    pub created_before: Option<String>,
    /// Only jobs older than this one (the cursor).
    pub before_id: Option<JobId>,
    /// Only jobs of this owner (a `submit` token's own jobs).
    pub owner: Option<String>,
    pub limit: u32,
}

/// What [`Store::request_cancel`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum CancelOutcome {
    NotFound,
    /// A queued job was cancelled at once.
    Cancelled(JobRecord),
    /// A running job was flagged; its worker stops within one iteration.
    Requested(JobRecord),
    /// The job had already ended.
    AlreadyFinished(JobRecord),
}

/// `StoreResult<Option<JobRecord>>` of job `$id` read through executor `$db`, the row locked
/// with `$lock` (a [`super::Dialect`] clause, or "").
macro_rules! fetch_job {
    ($db:expr, $id:expr, $lock:expr) => {{
        let sql = format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = $1{}", $lock);
        let row: Option<JobRow> = sqlx::query_as(sqlx::AssertSqlSafe(sql))
            .bind($id.to_string())
            .fetch_optional($db)
            .await?;
        row.map(JobRecord::try_from).transpose()
    }};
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
            .bind(job.document.to_string())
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

impl Store {
    /// Insert a job unless its idempotency key is known or `capacity` jobs are queued.
    /// (On PostgreSQL two replicas may race on one idempotency key: the loser's insert hits
    /// the unique index and is retried once, which then replays or reports the conflict. The
    /// capacity is a soft limit there: concurrent submissions may pass it by a few.)
    pub async fn submit_job(&self, job: NewJob, capacity: u64) -> StoreResult<SubmitOutcome> {
        match self.try_submit_job(&job, capacity).await {
            Err(StoreError::Database(sqlx::Error::Database(e)))
                if e.is_unique_violation() && job.idempotency_key.is_some() =>
            {
                self.try_submit_job(&job, capacity).await
            }
            other => other,
        }
    }

    async fn try_submit_job(&self, job: &NewJob, capacity: u64) -> StoreResult<SubmitOutcome> {
        if let Some(group) = self.backend.group_commit() {
            // SQLite: submissions arriving together share one transaction and one sync.
            return group.submit(job.clone(), capacity).await;
        }
        on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            let outcome = submit_in_tx!(tx, job, capacity)?;
            tx.commit().await?;
            Ok(outcome)
        })
    }

    pub async fn job(&self, id: JobId) -> StoreResult<Option<JobRecord>> {
        on_reader!(self, |db| fetch_job!(db, id, ""))
    }

    /// The stored canonical document of a job.
    pub async fn job_document(&self, id: JobId) -> StoreResult<Option<serde_json::Value>> {
        let text: Option<String> = on_reader!(self, |db| {
            sqlx::query_scalar("SELECT document FROM jobs WHERE id = $1")
                .bind(id.to_string())
                .fetch_optional(db)
                .await?
        });
        text.map(|t| serde_json::from_str(&t).map_err(corrupt))
            .transpose()
    }

    /// Up to `filter.limit` jobs, newest first.
    pub async fn list_jobs(&self, filter: &JobFilter) -> StoreResult<Vec<JobRecord>> {
        let rows: Vec<JobRow> = on_reader!(self, |db| {
            let mut q = QueryBuilder::new(format!("SELECT {JOB_COLUMNS} FROM jobs WHERE 1 = 1"));
            if let Some(state) = filter.state {
                q.push(" AND state = ").push_bind(state.as_str());
            }
            if let Some(after) = &filter.created_after {
                q.push(" AND created_at > ").push_bind(after.clone());
            }
            if let Some(before) = &filter.created_before {
                q.push(" AND created_at < ").push_bind(before.clone());
            }
            if let Some(owner) = &filter.owner {
                q.push(" AND owner = ").push_bind(owner.clone());
            }
            if let Some(id) = filter.before_id {
                q.push(" AND id < ").push_bind(id.to_string());
            }
            q.push(" ORDER BY id DESC LIMIT ")
                .push_bind(i64::from(filter.limit));
            q.build_query_as().fetch_all(db).await?
        });
        rows.into_iter().map(JobRecord::try_from).collect()
    }

    /// Cancel a queued job now, or flag a running one for its worker.
    pub async fn request_cancel(&self, id: JobId) -> StoreResult<CancelOutcome> {
        let (record, updated) = on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            let Some(record) = fetch_job!(&mut *tx, id, dialect.for_update())? else {
                return Ok(CancelOutcome::NotFound);
            };
            let now = now_text();
            let sql = match record.state {
                JobState::Queued => {
                    "UPDATE jobs SET state = 'cancelled', cancel_requested = TRUE, \
                     failure_reason = 'cancelled by request', finished_at = $1, \
                     updated_at = $1 WHERE id = $2"
                }
                JobState::Running => {
                    "UPDATE jobs SET cancel_requested = TRUE, updated_at = $1 WHERE id = $2"
                }
                _ => return Ok(CancelOutcome::AlreadyFinished(record)),
            };
            sqlx::query(sql)
                .bind(&now)
                .bind(id.to_string())
                .execute(&mut *tx)
                .await?;
            let updated = fetch_job!(&mut *tx, id, "")?.ok_or_else(|| corrupt(id))?;
            tx.commit().await?;
            (record, updated)
        });
        Ok(match record.state {
            JobState::Queued => CancelOutcome::Cancelled(updated),
            _ => CancelOutcome::Requested(updated),
        })
    }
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
