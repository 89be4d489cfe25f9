//! JSON renderings of jobs and the parsing of ids and times in requests.

use crate::auth::Caller;
use crate::http::AppState;
use crate::http::error::ApiError;
use crate::planning::optimized::Truncation;
use crate::planning::{JobFailure, Progress};
use crate::store::JobId;
use crate::store::{JobRecord, JobState};
use serde::Serialize;
use serde_json::Value;
use utoipa::ToSchema;

/// The job resource of `GET /v1/jobs/{id}` (and of lists, submissions and events).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = Job)]
pub struct JobResource {
    /// Job id (UUID v7, time-ordered).
    #[schema(format = "uuid")]
    pub id: String,
    pub state: JobState,
    /// The planner that runs the job: `benchmark` or `optimized`.
    pub planner: String,
    /// Seed of every random choice of the planner, 0..=2^64−1.
    #[schema(format = "uint64", maximum = 18446744073709551615.0)]
    pub seed: u64,
    /// Runs of the job started so far (every claim). Only runs that crashed or lost their
    /// lease count toward the service's attempt limit; runs a clean shutdown re-queued do not.
    pub attempts: u32,
    /// A cancellation was asked for and the job has not ended yet.
    pub cancel_requested: bool,
    /// Where the planner is; `null` before it starts.
    pub progress: Option<Progress>,
    /// Why a failed job failed, in one line; `null` otherwise.
    pub failure_reason: Option<String>,
    /// The structured failure of a failed job; `null` otherwise.
    pub failure: Option<JobFailure>,
    /// Set on a succeeded job whose plan the time budget (`planner.time_budget_s`) cut short:
    /// why, in which stage and after how much of the budget; its plan says the same
    /// (`optimization.truncated`). `null` for a plan that was not cut, which is the same bit
    /// for bit on any host and under any load.
    pub truncated: Option<Truncation>,
    /// When the job was accepted (RFC 3339, UTC).
    #[schema(format = DateTime)]
    pub created_at: String,
    /// When its current or last attempt started.
    #[schema(format = DateTime)]
    pub started_at: Option<String>,
    /// When it ended.
    #[schema(format = DateTime)]
    pub finished_at: Option<String>,
    /// When the resource last changed.
    #[schema(format = DateTime)]
    pub updated_at: String,
    /// Name of the submitting token; `null` when access control was off.
    pub owner: Option<String>,
    pub links: JobLinks,
}

/// Where the job's sub-resources are (paths on this service).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JobLinks {
    #[serde(rename = "self")]
    pub self_: String,
    pub events: String,
    pub cancel: String,
    pub plan: String,
    pub trajectory: String,
    pub history: String,
    pub top_view_svg: String,
    pub energy_svg: String,
    pub motion_svg: String,
    pub convergence_svg: String,
    pub vda5050: String,
}

impl JobResource {
    /// The resource of `record`; `progress` overrides the stored progress with a fresher
    /// in-memory report.
    pub fn of(record: &JobRecord, progress: Option<&Progress>) -> Self {
        let id = record.id;
        JobResource {
            id: id.to_string(),
            state: record.state,
            planner: record.planner.clone(),
            seed: record.seed,
            attempts: record.attempts,
            cancel_requested: record.cancel_requested,
            progress: progress.or(record.progress.as_ref()).cloned(),
            failure_reason: record.failure_reason.clone(),
            failure: record.failure.clone(),
            truncated: record.truncated.clone(),
            created_at: record.created_at.clone(),
            started_at: record.started_at.clone(),
            finished_at: record.finished_at.clone(),
            updated_at: record.updated_at.clone(),
            owner: record.owner.clone(),
            links: JobLinks {
                self_: format!("/v1/jobs/{id}"),
                events: format!("/v1/jobs/{id}/events"),
                cancel: format!("/v1/jobs/{id}/cancel"),
                plan: format!("/v1/jobs/{id}/plan"),
                trajectory: format!("/v1/jobs/{id}/trajectory"),
                history: format!("/v1/jobs/{id}/history"),
                top_view_svg: format!("/v1/jobs/{id}/plots/top-view.svg"),
                energy_svg: format!("/v1/jobs/{id}/plots/energy.svg"),
                motion_svg: format!("/v1/jobs/{id}/plots/motion.svg"),
                convergence_svg: format!("/v1/jobs/{id}/plots/convergence.svg"),
                vda5050: format!("/v1/jobs/{id}/vda5050"),
            },
        }
    }
}

/// One page of `GET /v1/jobs`, newest first.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JobList {
    pub jobs: Vec<JobResource>,
    /// `cursor` of the next page; `null` on the last page.
    pub next_cursor: Option<String>,
}

/// The job resource as JSON (see [`JobResource`]).
pub fn job_json(record: &JobRecord, progress: Option<&Progress>) -> Value {
    serde_json::to_value(JobResource::of(record, progress)).expect("a job resource is JSON")
}

/// The job `id` when it exists and `caller` may see it. A job of another owner answers the
/// same 404 as a missing one, so its existence is not disclosed.
pub async fn visible_job(
    state: &AppState,
    caller: &Caller,
    id: JobId,
) -> Result<JobRecord, ApiError> {
    state
        .store
        .job(id)
        .await?
        .filter(|r| caller.may_see(r.owner.as_deref()))
        .ok_or_else(|| ApiError::NotFound(format!("no job {id}")))
}

/// A job id from a path segment (400 when it is not one).
pub fn parse_id(raw: &str) -> Result<JobId, ApiError> {
    raw.parse()
        .map_err(|e: crate::store::BadJobId| ApiError::BadRequest(e.to_string()))
}

/// An RFC 3339 time from a query parameter, in the stored format.
pub fn parse_time(name: &str, raw: &str) -> Result<String, ApiError> {
    chrono::DateTime::parse_from_rfc3339(raw)
        .map(|t| crate::store::time_text(t.with_timezone(&chrono::Utc)))
        .map_err(|_| {
            ApiError::BadRequest(format!(
                "{name}: `{raw}` is not an RFC 3339 time such as 2026-01-31T12:00:00Z"
            ))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_in_any_offset_are_normalised_to_utc() {
        assert_eq!(
            parse_time("t", "2026-01-31T13:00:00+01:00").unwrap(),
            "2026-01-31T12:00:00.000000Z"
        );
        assert!(parse_time("t", "yesterday").is_err());
    }
}
