//! Downloads of a succeeded job: `/plan`, `/trajectory` (JSON, CSV or ROS layout; the stored
//! samples, or with `?rate_hz=R` the motion sampled every 1/R s), `/motion` (the continuous
//! form), `/history` and `/pareto`, each rendered from the job's plan record, with ETag/304
//! and gzip (plots and the VDA 5050 order: [`super::plots`], [`super::vda5050`]).

use super::AppState;
use super::error::ApiError;
use super::resource::{parse_id, visible_job};
use crate::auth::Caller;
use crate::planning::{RateError, SampleRate, sample_at_rate};
use crate::render::{ROS_MEDIA_TYPE, TrajectoryFormat, history_json, motion_json, plan_json};
use crate::store::{JobRecord, JobState};
use crate::validation::{FieldError, ValidationErrors};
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

/// `GET /v1/jobs/{id}/motion`: the continuous motion stored with the plan; 404 for a plan
/// stored before it was kept.
pub async fn motion(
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
            "motion.json",
            "application/json",
            move |r| motion_json(r).ok_or_else(|| ApiError::NotFound(no_motion(id))),
        )
        .await?;
    Ok(prepared.respond(&headers))
}

fn no_motion(id: crate::store::JobId) -> String {
    format!("the plan of job {id} was stored before its continuous motion was kept")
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
    rate_hz: Option<String>,
}

/// The rule of `rate_hz`, as problems state it.
const RATE_RULE: &str = "must be a number from 1 to 1000 Hz";

fn rate_problem(rule: String) -> ApiError {
    ApiError::Validation(ValidationErrors(vec![FieldError {
        field: "rate_hz".into(),
        rule,
    }]))
}

/// The rate asked for by `?rate_hz=`: 400 when it is not a number, 422 outside 1..=1000.
fn choose_rate(query: &TrajectoryQuery) -> Result<Option<SampleRate>, ApiError> {
    let Some(raw) = &query.rate_hz else {
        return Ok(None);
    };
    let hz: f64 = raw.trim().parse().map_err(|_| {
        ApiError::BadRequest(format!("rate_hz: `{raw}` is not a number; it {RATE_RULE}"))
    })?;
    SampleRate::new(hz)
        .map(Some)
        .map_err(|_| rate_problem(format!("{RATE_RULE}, got {raw}")))
}

/// The trajectory of `record` at `rate` in `format`.
fn render_at_rate(
    record: &crate::render::PlanRecord,
    rate: SampleRate,
    format: TrajectoryFormat,
) -> Result<Vec<u8>, ApiError> {
    match sample_at_rate(record.job.robot(), &record.result.plan, rate) {
        Ok(samples) => Ok(format.render(&samples)),
        Err(e @ RateError::TooManySamples { .. }) => Err(rate_problem(e.to_string())),
        Err(RateError::NoMotion) => Err(ApiError::Conflict(format!(
            "rate_hz cannot be served: {}; the stored samples are (no rate_hz)",
            RateError::NoMotion
        ))),
        Err(e) => Err(ApiError::Internal(format!(
            "sampling the stored motion: {e}"
        ))),
    }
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

/// `GET /v1/jobs/{id}/trajectory`: the stored samples, or with `?rate_hz=R` the motion
/// sampled every 1/R s from the continuous form ([`sample_at_rate`]).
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
    let rate = choose_rate(&query)?;
    let variant = (format.cache_name(), rate.map(|r| r.hz().to_bits()));
    let prepared = state
        .downloads
        .rendered_variant(
            &state.store,
            id,
            variant,
            format.content_type(),
            move |r| match rate {
                None => Ok(format.render(&r.result.plan.samples)),
                Some(rate) => render_at_rate(r, rate, format),
            },
        )
        .await?;
    Ok(prepared.respond(&headers))
}
