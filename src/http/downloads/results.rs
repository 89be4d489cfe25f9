//! Downloads of a succeeded job: `/plan`, `/trajectory` (JSON, CSV or ROS layout; the stored
//! samples, or with `?rate_hz=R` the motion sampled every 1/R s), `/motion` (the continuous
//! form), `/history` and `/pareto`, each rendered from the job's plan record by
//! [`DownloadRequest::send`], with ETag/304 and gzip (plots and the VDA 5050 order:
//! [`super::plots`], [`super::vda5050`]).

use super::download_cache::Variant;
use crate::auth::Caller;
use crate::http::AppState;
use crate::http::describe::{answers, bodies, params};
use crate::http::error::ApiError;
use crate::http::jobs::resource::{parse_id, visible_job};
use crate::planning::optimized::ConvergenceHistory;
use crate::planning::{ParetoCurve, RateError, SampleRate, sample_at_rate};
use crate::render::trajectory_format::RosTrajectory;
use crate::render::{
    MotionBody, PlanBody, PlanRecord, ROS_MEDIA_TYPE, TrajectoryFormat, TrajectoryTable,
    history_json, motion_json, plan_json,
};
use crate::store::{JobId, JobRecord, JobState};
use crate::validation::{FieldError, ValidationErrors};
use axum::extract::rejection::QueryRejection;
use axum::extract::{FromRequestParts, Path, Query};
use axum::http::request::Parts;
use axum::http::{HeaderMap, header};
use axum::response::Response;
use serde::Deserialize;
use utoipa::IntoParams;

/// Media type of the JSON downloads.
const JSON: &str = "application/json";

/// The record of job `raw`: 404 for an unknown job (or one `caller` may not see), 409 unless
/// it succeeded.
pub(in crate::http) async fn require_succeeded(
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

/// What a download handler needs of its request besides the path: the service, the caller
/// and the headers (conditional and compressed answers, content negotiation).
pub(in crate::http) struct DownloadRequest {
    state: AppState,
    caller: Caller,
    headers: HeaderMap,
}

impl FromRequestParts<AppState> for DownloadRequest {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        Ok(DownloadRequest {
            caller: Caller::from_request_parts(parts, state).await?,
            state: state.clone(),
            headers: parts.headers.clone(),
        })
    }
}

impl DownloadRequest {
    /// Representation `variant` of succeeded job `raw_id` in `content_type`: rendered from
    /// the job's plan record by `render` on a blocking thread once (later requests are
    /// answered from the cache; a failed render is not kept), then answered as the headers
    /// ask (304 for a matching `If-None-Match`, gzip when accepted). 400 for a malformed id,
    /// 404 for an unknown job (or one the caller may not see), 409 unless it succeeded, and
    /// whatever `render` answers.
    pub(in crate::http) async fn send(
        &self,
        raw_id: &str,
        variant: Variant,
        content_type: &'static str,
        render: impl FnOnce(JobId, &PlanRecord) -> Result<Vec<u8>, ApiError> + Send + 'static,
    ) -> Result<Response, ApiError> {
        let state = &self.state;
        let id = require_succeeded(state, &self.caller, raw_id).await?.id;
        let prepared = state
            .downloads
            .rendered_variant(
                &state.store,
                &state.engine,
                id,
                variant,
                content_type,
                move |r| render(id, r),
            )
            .await?;
        Ok(prepared.respond(&self.headers))
    }
}

/// The plan of a succeeded job
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/plan",
    operation_id = "getPlan",
    params(params::JobId, params::Conditional),
    responses(
        (
            status = 200,
            description = "Stops, segments, energies, seed and solver version, feasibility",
            body = PlanBody,
            headers(("ETag" = String, description = "Strong ETag of the representation")),
        ),
        answers::Download,
    ),
)]
pub async fn plan(request: DownloadRequest, Path(id): Path<String>) -> Result<Response, ApiError> {
    let plan = ("plan.json", None);
    request.send(&id, plan, JSON, |_, r| Ok(plan_json(r))).await
}

/// The continuous motion of the plan: per segment its path and time law
///
/// Per segment its kind, task, start and duration, the path coefficients (quartic q(s) = q0 + p3 s² + p4 s³ + p5 s⁴ + p6 (−s² + 4s³ − 5s⁴ + 2s⁵), or the task line) and the time law s(t) (quadratic or a squared-speed profile), from which the state at any instant follows (docs/service.md). 404 for a plan stored before the motion was kept.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/motion",
    operation_id = "getMotion",
    params(params::JobId, params::Conditional),
    responses(
        (
            status = 200,
            description = "The continuous motion",
            body = MotionBody,
            headers(("ETag" = String, description = "Strong ETag of the representation")),
        ),
        answers::Download,
    ),
)]
pub async fn motion(
    request: DownloadRequest,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let motion = ("motion.json", None);
    request
        .send(&id, motion, JSON, |id, r| {
            motion_json(r).ok_or_else(|| ApiError::NotFound(no_motion(id)))
        })
        .await
}

fn no_motion(id: JobId) -> String {
    format!("the plan of job {id} was stored before its continuous motion was kept")
}

/// The energy–cycle-time curve stored with the plan
///
/// For takt times from the fastest cycle the plan's paths allow upwards, the least energy found, with the plan's own point and the benchmark's. Only for jobs whose document asks for it (planner.pareto_points > 0); others answer 404.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/pareto",
    operation_id = "getPareto",
    params(params::JobId, params::Conditional),
    responses(
        (
            status = 200,
            description = "The curve",
            body = ParetoCurve,
            headers(("ETag" = String, description = "Strong ETag of the representation")),
        ),
        answers::Download,
    ),
)]
pub async fn pareto(
    request: DownloadRequest,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let pareto = ("pareto.json", None);
    request
        .send(&id, pareto, JSON, |id, r| match &r.result.plan.pareto {
            Some(curve) => serde_json::to_vec(curve)
                .map_err(|e| ApiError::Internal(format!("the curve of job {id}: {e}"))),
            None => Err(ApiError::NotFound(format!(
                "job {id} has no energy–cycle-time curve: its document did not ask for one \
                 (planner.pareto_points)"
            ))),
        })
        .await
}

/// Convergence histories per stage and segment
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/history",
    operation_id = "getHistory",
    params(params::JobId, params::Conditional),
    responses(
        (
            status = 200,
            description = "Convergence histories",
            body = ConvergenceHistory,
            headers(("ETag" = String, description = "Strong ETag of the representation")),
        ),
        answers::Download,
    ),
)]
pub async fn history(
    request: DownloadRequest,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let history = ("history.json", None);
    request
        .send(&id, history, JSON, |_, r| Ok(history_json(r)))
        .await
}

/// Query of `GET /v1/jobs/{id}/trajectory`.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct TrajectoryQuery {
    /// json (default), csv or ros; else chosen by Accept
    #[param(inline, value_type = Option<FormatName>)]
    format: Option<String>,
    /// Sample every 1/rate_hz s from 0 to the plan's duration (the last sample at the end), evaluated from the continuous motion; 1..1000 Hz, integer or real. Without it the plan's stored samples.
    #[param(value_type = Option<f64>, minimum = 1, maximum = 1000)]
    rate_hz: Option<String>,
}

/// The names of `?format=`.
struct FormatName;

impl utoipa::PartialSchema for FormatName {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        crate::http::describe::one_of_names(&["json", "csv", "ros"])
    }
}

impl utoipa::ToSchema for FormatName {}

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
    record: &PlanRecord,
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

/// The sampled trajectory (JSON, CSV or ROS JointTrajectory layout)
///
/// The plan's stored samples, or with rate_hz the motion sampled every 1/rate_hz s from its continuous form. A rate_hz that is not a number is 400; one outside 1..1000 (or one giving more than 500000 samples) 422 with errors[].field rate_hz; 409 when the plan was stored before its continuous motion was kept.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/trajectory",
    operation_id = "getTrajectory",
    params(params::JobId, params::Conditional, TrajectoryQuery),
    responses(
        (
            status = 200,
            description = "The trajectory",
            headers(("ETag" = String, description = "Strong ETag of the representation")),
            content(
                (TrajectoryTable = "application/json"),
                (inline(bodies::TrajectoryCsv) = "text/csv"),
                (RosTrajectory = "application/vnd.ros.joint-trajectory+json"),
            ),
        ),
        answers::Download,
        answers::NotAcceptable,
        answers::Unprocessable,
    ),
)]
// The stored samples, or with `?rate_hz=R` the motion sampled every 1/R s from the continuous
// form (`sample_at_rate`).
pub async fn trajectory(
    request: DownloadRequest,
    Path(id): Path<String>,
    query: Result<Query<TrajectoryQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(query) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    // The request's own faults first (as for the VDA 5050 order), then the job's.
    parse_id(&id)?;
    let format = choose_format(&query, &request.headers)?;
    let rate = choose_rate(&query)?;
    let variant = (format.cache_name(), rate.map(|r| r.hz().to_bits()));
    request
        .send(
            &id,
            variant,
            format.content_type(),
            move |_, r| match rate {
                None => Ok(format.render(&r.result.plan.samples)),
                Some(rate) => render_at_rate(r, rate, format),
            },
        )
        .await
}
