//! The `jobs` table: submission (with idempotency and queue capacity), lookup, listing and
//! cancellation. The queue side (claim, lease, results) is in `queue.rs`.

use crate::store::JobId;
use crate::store::begin_write::BeginWrite;
use crate::store::connection::handle::Store;
use crate::store::error::{StoreError, StoreResult};
use crate::store::records::{JOB_COLUMNS, JobRecord, JobRow, JobState, corrupt};
use crate::store::submit::{NewJob, SubmitOutcome};
use crate::store::timestamp::now_text;
use sqlx::QueryBuilder;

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
