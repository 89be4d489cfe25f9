//! JSON renderings of jobs and the parsing of ids and times in requests.

use super::AppState;
use super::error::ApiError;
use crate::auth::Caller;
use crate::planning::Progress;
use crate::store::JobId;
use crate::store::JobRecord;
use serde_json::{Value, json};

/// The job resource of `GET /v1/jobs/{id}` (and of lists, submissions and events);
/// `progress` overrides the stored progress with a fresher in-memory report.
pub fn job_json(record: &JobRecord, progress: Option<&Progress>) -> Value {
    let id = record.id;
    let progress = progress.or(record.progress.as_ref());
    json!({
        "id": id.to_string(),
        "state": record.state.as_str(),
        "planner": record.planner,
        "seed": record.seed,
        "attempts": record.attempts,
        "cancel_requested": record.cancel_requested,
        "progress": progress,
        "failure_reason": record.failure_reason,
        "failure": record.failure,
        "created_at": record.created_at,
        "started_at": record.started_at,
        "finished_at": record.finished_at,
        "updated_at": record.updated_at,
        "owner": record.owner,
        "links": {
            "self": format!("/v1/jobs/{id}"),
            "events": format!("/v1/jobs/{id}/events"),
            "cancel": format!("/v1/jobs/{id}/cancel"),
            "plan": format!("/v1/jobs/{id}/plan"),
            "trajectory": format!("/v1/jobs/{id}/trajectory"),
            "history": format!("/v1/jobs/{id}/history"),
            "top_view_svg": format!("/v1/jobs/{id}/plots/top-view.svg"),
            "energy_svg": format!("/v1/jobs/{id}/plots/energy.svg"),
            "convergence_svg": format!("/v1/jobs/{id}/plots/convergence.svg"),
            "vda5050": format!("/v1/jobs/{id}/vda5050"),
        },
    })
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
