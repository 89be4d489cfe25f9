//! Downloads of a succeeded job: `/plan`, `/trajectory` (JSON, CSV or ROS layout),
//! `/history` and `/pareto`, each rendered from the job's plan record, with ETag/304 and gzip (plots and
//! the VDA 5050 order: [`super::plots`], [`super::vda5050`]).

use super::AppState;
use super::error::ApiError;
use super::resource::{parse_id, visible_job};
use crate::auth::Caller;
use crate::render::{ROS_MEDIA_TYPE, TrajectoryFormat, history_json, plan_json};
use crate::store::{JobRecord, JobState};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, header};
use axum::response::Response;
use serde::Deserialize;

/// The record of job `raw`: 404 for an unknown job (or one `caller` may not see), 409 unless
/// it succeeded.
pub(super) async fn require_succeeded(
    state: &AppState,
    caller: &Caller,
    raw: &str,
) -> Result<JobRecord, ApiError> {
    let id = parse_id(raw)?;
    let record = visible_job(state, caller, id).await?;
    match record.state {
        JobState::Succeeded => Ok(record),
        JobState::Failed | JobState::Cancelled => Err(ApiError::Conflict(format!(
            "job {id} {} and has no result: {}",
            record.state.as_str(),
            record
                .failure_reason
                .as_deref()
                .unwrap_or("no reason recorded")
        ))),
        other => Err(ApiError::Conflict(format!(
            "job {id} is {}; its result is available once it has succeeded",
            other.as_str()
        ))),
    }
}

/// `GET /v1/jobs/{id}/plan`.
pub async fn plan(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = require_succeeded(&state, &caller, &id).await?.id;
    let prepared = state
        .downloads
        .rendered(&state.store, id, "plan.json", "application/json", |r| {
            Ok(plan_json(r))
        })
        .await?;
    Ok(prepared.respond(&headers))
}

/// `GET /v1/jobs/{id}/pareto`: the energy–cycle-time curve stored with the plan; 404 when
/// the job did not ask for one (`planner.pareto_points`).
pub async fn pareto(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = require_succeeded(&state, &caller, &id).await?.id;
    let prepared = state
        .downloads
        .rendered(
            &state.store,
            id,
            "pareto.json",
            "application/json",
            move |r| match &r.result.plan.pareto {
                Some(curve) => serde_json::to_vec(curve)
                    .map_err(|e| ApiError::Internal(format!("the curve of job {id}: {e}"))),
                None => Err(ApiError::NotFound(format!(
                    "job {id} has no energy–cycle-time curve: its document did not ask for one \
                     (planner.pareto_points)"
                ))),
            },
        )
        .await?;
    Ok(prepared.respond(&headers))
}

/// `GET /v1/jobs/{id}/history`.
pub async fn history(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let id = require_succeeded(&state, &caller, &id).await?.id;
    let prepared = state
        .downloads
        .rendered(&state.store, id, "history.json", "application/json", |r| {
            Ok(history_json(r))
        })
        .await?;
    Ok(prepared.respond(&headers))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryQuery {
    format: Option<String>,
}

/// The format asked for by `?format=` or else by `Accept` (JSON when neither says).
fn choose_format(
    query: &TrajectoryQuery,
    headers: &HeaderMap,
) -> Result<TrajectoryFormat, ApiError> {
    if let Some(name) = &query.format {
        return TrajectoryFormat::from_name(name).ok_or_else(|| {
            ApiError::BadRequest(format!("format: `{name}` is not one of json, csv, ros"))
        });
    }
    let Some(accept) = headers.get(header::ACCEPT).and_then(|v| v.to_str().ok()) else {
        return Ok(TrajectoryFormat::Json);
    };
    let mut ranges: Vec<(f64, usize, String)> = accept
        .split(',')
        .enumerate()
        .map(|(i, item)| {
            let mut parts = item.split(';').map(str::trim);
            let media = parts.next().unwrap_or("").to_ascii_lowercase();
            let q = parts
                .find_map(|p| p.strip_prefix("q=").and_then(|q| q.parse::<f64>().ok()))
                .unwrap_or(1.0);
            (q, i, media)
        })
        .filter(|(q, _, _)| *q > 0.0)
        .collect();
    ranges.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    for (_, _, media) in ranges {
        match media.as_str() {
            "text/csv" | "text/*" => return Ok(TrajectoryFormat::Csv),
            m if m == ROS_MEDIA_TYPE => return Ok(TrajectoryFormat::Ros),
            "application/json" | "application/*" | "*/*" => return Ok(TrajectoryFormat::Json),
            _ => {}
        }
    }
    Err(ApiError::NotAcceptable(format!(
        "the trajectory is available as application/json, text/csv or {ROS_MEDIA_TYPE}"
    )))
}

/// `GET /v1/jobs/{id}/trajectory`.
pub async fn trajectory(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
    query: Result<Query<TrajectoryQuery>, QueryRejection>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let Query(query) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let id = require_succeeded(&state, &caller, &id).await?.id;
    let format = choose_format(&query, &headers)?;
    let prepared = state
        .downloads
        .rendered(
            &state.store,
            id,
            format.cache_name(),
            format.content_type(),
            move |r| Ok(format.render(&r.result.plan.samples)),
        )
        .await?;
    Ok(prepared.respond(&headers))
}
