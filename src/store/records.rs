//! The `jobs` table's rows: a job's life-cycle state, the record read back, and the
//! progress column's encoding.

use super::error::{StoreError, StoreResult};
use crate::planning::optimized::Truncation;
use crate::planning::{JobFailure, Progress};
use crate::store::JobId;
use serde::{Deserialize, Serialize};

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
    /// The structured failure of a failed job.
    pub failure: Option<JobFailure>,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub updated_at: String,
    /// Name of the token that submitted the job; None when access control was off.
    pub owner: Option<String>,
    /// How the time budget cut a succeeded job's plan short, if it did.
    pub truncated: Option<Truncation>,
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

pub(super) fn corrupt(detail: impl std::fmt::Display) -> StoreError {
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

/// Serialise progress for storage, refusing NaN/∞ (they would be written as `null`).
pub(super) fn finite_json(progress: &Progress, what: &str) -> StoreResult<String> {
    if let Some(cost) = progress.best_cost
        && !cost.is_finite()
    {
        return Err(StoreError::NonFinite(format!("{what}.best_cost = {cost}")));
    }
    Ok(serde_json::to_string(progress).expect("progress serialises"))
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
