//! The durable queue on the `jobs` table: a worker claims the oldest queued job with a lease
//! and a new attempt number, keeps the lease alive with heartbeats, and ends the job. Every
//! write after the claim is guarded by `WHERE id = ? AND attempts = ? AND state = 'running'
//! AND lease_owner = ?`, so a worker whose lease was taken over cannot touch the job.
//! On PostgreSQL the claim skips rows locked by another replica's concurrent claim.
//!
//! `attempts` counts every claim and never goes down, so it stays a fencing token. A claim a
//! draining service hands back ([`Store::requeue`]) also counts in `drain_requeues`; only the
//! others, claims that crashed or whose lease expired, count toward the attempts limit.

use crate::planning::{JobFailure, Progress};
use crate::store::JobId;
use crate::store::begin_write::BeginWrite;
use crate::store::connection::handle::Store;
use crate::store::error::{StoreError, StoreResult};
use crate::store::records::{JobState, finite_json};
use crate::store::timestamp::{now_text, time_text};
use std::time::Duration;

/// A job handed to a worker.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimedJob {
    pub id: JobId,
    /// Attempt number of this claim (1 for the first run).
    pub attempt: u32,
    /// The canonical job document, as it was stored on submission.
    pub document: std::sync::Arc<str>,
    pub seed: u64,
    pub planner: String,
}

/// The guard every post-claim write checks.
#[derive(Debug, Clone, Copy)]
pub struct Lease<'a> {
    pub id: JobId,
    pub attempt: u32,
    pub owner: &'a str,
}

/// What a heartbeat found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeartbeatOutcome {
    /// Still ours; `cancel_requested` tells whether a cancel was asked for meanwhile.
    Owned { cancel_requested: bool },
    /// The job is no longer ours (re-queued, taken over or ended).
    Lost,
}

fn expiry(lease: Duration) -> String {
    let lease = chrono::Duration::from_std(lease).unwrap_or(chrono::Duration::seconds(30));
    time_text(chrono::Utc::now() + lease)
}

impl Store {
    /// Claim the oldest queued job for `owner`, with a lease of `lease`.
    pub async fn claim_next(
        &self,
        owner: &str,
        lease: Duration,
    ) -> StoreResult<Option<ClaimedJob>> {
        let now = now_text();
        let expires = expiry(lease);
        let row: Option<(String, i64, String, i64, String)> = on_writer!(self, |db, dialect| {
            let sql = format!(
                "UPDATE jobs SET state = 'running', attempts = attempts + 1, lease_owner = $1, \
                 lease_expires_at = $2, heartbeat_at = $3, started_at = $3, updated_at = $3 \
                 WHERE state = 'queued' AND id = (SELECT id FROM jobs WHERE state = 'queued' \
                 ORDER BY id LIMIT 1{}) RETURNING id, attempts, document, seed, planner",
                dialect.skip_locked()
            );
            sqlx::query_as(sqlx::AssertSqlSafe(sql))
                .bind(owner)
                .bind(&expires)
                .bind(&now)
                // Every row is read so that the statement runs to its end, where an
                // autocommit write commits: a commit that fails (a full disk) is an error
                // here, not a claim that was never stored.
                .fetch_all(db)
                .await?
                .into_iter()
                .next()
        });
        let Some((id, attempts, document, seed, planner)) = row else {
            return Ok(None);
        };
        let corrupt = |d: String| crate::store::error::StoreError::Corrupt {
            table: "jobs",
            detail: d,
        };
        Ok(Some(ClaimedJob {
            id: id
                .parse()
                .map_err(|e: crate::store::BadJobId| corrupt(e.to_string()))?,
            attempt: attempts as u32,
            document: document.into(),
            seed: seed as u64,
            planner,
        }))
    }

    /// Extend the lease and record the latest progress.
    pub async fn heartbeat(
        &self,
        lease: Lease<'_>,
        duration: Duration,
        progress: Option<&Progress>,
    ) -> StoreResult<HeartbeatOutcome> {
        let progress = match progress {
            Some(p) => Some(finite_json(p, "progress")?),
            None => None,
        };
        let now = now_text();
        let expires = expiry(duration);
        let flag: Option<bool> = on_writer!(self, |db, dialect| {
            sqlx::query_scalar(
                "UPDATE jobs SET lease_expires_at = $1, heartbeat_at = $2, updated_at = $2, \
                 progress = coalesce($3, progress) \
                 WHERE id = $4 AND attempts = $5 AND state = 'running' AND lease_owner = $6 \
                 RETURNING cancel_requested",
            )
            .bind(&expires)
            .bind(&now)
            .bind(&progress)
            .bind(lease.id.to_string())
            .bind(i64::from(lease.attempt))
            .bind(lease.owner)
            // Run to the end, where the autocommit write commits (see `claim_next`).
            .fetch_all(db)
            .await?
            .into_iter()
            .next()
        });
        Ok(match flag {
            Some(cancel_requested) => HeartbeatOutcome::Owned { cancel_requested },
            None => HeartbeatOutcome::Lost,
        })
    }

    /// End an owned job as failed or cancelled with `reason`; false if no longer owned.
    pub async fn finish_unsuccessful(
        &self,
        lease: Lease<'_>,
        state: JobState,
        reason: &str,
        failure: Option<&JobFailure>,
        progress: Option<&Progress>,
    ) -> StoreResult<bool> {
        if let Some(amount) = failure.and_then(|f| f.amount)
            && !amount.is_finite()
        {
            return Err(StoreError::NonFinite(format!("failure.amount = {amount}")));
        }
        let failure = failure.map(|f| serde_json::to_string(f).expect("a failure serialises"));
        debug_assert!(matches!(state, JobState::Failed | JobState::Cancelled));
        let progress = progress.map(|p| finite_json(p, "progress")).transpose()?;
        let now = now_text();
        let done = on_writer!(self, |db, dialect| {
            sqlx::query(
                "UPDATE jobs SET state = $1, failure_reason = $2, finished_at = $3, \
                 updated_at = $3, lease_owner = NULL, lease_expires_at = NULL, \
                 progress = COALESCE($7, progress), failure = $8 \
                 WHERE id = $4 AND attempts = $5 AND state = 'running' AND lease_owner = $6",
            )
            .bind(state.as_str())
            .bind(reason)
            .bind(&now)
            .bind(lease.id.to_string())
            .bind(i64::from(lease.attempt))
            .bind(lease.owner)
            .bind(&progress)
            .bind(&failure)
            .execute(db)
            .await?
            .rows_affected()
        });
        Ok(done == 1)
    }

    /// Put an owned job back in the queue (shutdown checkpoint) without using up its
    /// attempt; false if no longer owned.
    pub async fn requeue(&self, lease: Lease<'_>) -> StoreResult<bool> {
        let now = now_text();
        let done = on_writer!(self, |db, dialect| {
            sqlx::query(
                "UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
                 drain_requeues = drain_requeues + 1, updated_at = $1 WHERE id = $2 AND attempts = $3 AND state = 'running' \
                 AND lease_owner = $4",
            )
            .bind(&now)
            .bind(lease.id.to_string())
            .bind(i64::from(lease.attempt))
            .bind(lease.owner)
            .execute(db)
            .await?
            .rows_affected()
        });
        Ok(done == 1)
    }

    /// Re-queue jobs left `running` — all of them at start-up (`only_expired = false`), or
    /// those whose lease ran out. A job whose claims that did not end in a drain's re-queue
    /// number `max_attempts` fails instead.
    /// Returns (re-queued, failed).
    pub async fn recover_running(
        &self,
        only_expired: bool,
        max_attempts: u32,
    ) -> StoreResult<(u64, u64)> {
        let now = now_text();
        let scope = if only_expired {
            "state = 'running' AND lease_expires_at < $1"
        } else {
            "state = 'running' AND $1 = $1"
        };
        let worn_out = format!(
            "SELECT id, attempts - drain_requeues FROM jobs \
             WHERE {scope} AND attempts - drain_requeues >= $2 ORDER BY id"
        );
        let requeue = format!(
            "UPDATE jobs SET state = 'queued', updated_at = $1, lease_owner = NULL, \
             lease_expires_at = NULL WHERE {scope}"
        );
        let (requeued, failed) = on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            let rows: Vec<(String, i64)> = sqlx::query_as(sqlx::AssertSqlSafe(worn_out))
                .bind(&now)
                .bind(i64::from(max_attempts))
                .fetch_all(&mut *tx)
                .await?;
            for (id, attempts) in &rows {
                let failure = JobFailure::abandoned(u32::try_from(*attempts).unwrap_or(u32::MAX));
                sqlx::query(
                    "UPDATE jobs SET state = 'failed', finished_at = $1, updated_at = $1, \
                     lease_owner = NULL, lease_expires_at = NULL, failure_reason = $2, \
                     failure = $3 WHERE id = $4",
                )
                .bind(&now)
                .bind(failure.summary())
                .bind(serde_json::to_string(&failure).expect("a failure serialises"))
                .bind(id)
                .execute(&mut *tx)
                .await?;
            }
            let requeued = sqlx::query(sqlx::AssertSqlSafe(requeue))
                .bind(&now)
                .execute(&mut *tx)
                .await?
                .rows_affected();
            tx.commit().await?;
            (requeued, rows.len() as u64)
        });
        Ok((requeued, failed))
    }
}
