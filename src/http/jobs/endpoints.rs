//! `POST /v1/jobs`, `GET /v1/jobs`, `GET /v1/jobs/{id}`, `POST /v1/jobs/{id}/cancel`.

use super::pagination::next_link;
use super::resource::{JobList, JobResource, job_json, parse_id, parse_time, visible_job};
use crate::auth::Caller;
use crate::http::AppState;
use crate::http::describe::{answers, example_job, params};
use crate::http::error::ApiError;
use crate::job::JobDocument;
use crate::optimize::CancelReason;
use crate::runner::engine::{EngineRejection, MalformedBody};
use crate::store::JobId;
use crate::store::{CancelOutcome, JobFilter, JobState, NewJob, SubmitOutcome};
use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use sha2::{Digest, Sha256};
use utoipa::IntoParams;

/// Seconds a client is told to wait when the queue is full.
const QUEUE_FULL_RETRY_S: u64 = 5;
const DEFAULT_PAGE: u32 = 20;
const MAX_PAGE: u32 = 100;

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(value) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let key = value
        .to_str()
        .ok()
        .filter(|k| (1..=255).contains(&k.len()) && k.bytes().all(|b| b.is_ascii_graphic()));
    key.map(|k| Some(k.to_owned())).ok_or_else(|| {
        ApiError::BadRequest("Idempotency-Key must be 1 to 255 visible ASCII characters".into())
    })
}

fn require_json(headers: &HeaderMap) -> Result<(), ApiError> {
    let media = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .map(|v| {
            v.split(';')
                .next()
                .unwrap_or("")
                .trim()
                .to_ascii_lowercase()
        });
    match media.as_deref() {
        Some("application/json") => Ok(()),
        Some(m) if m.starts_with("application/") && m.ends_with("+json") => Ok(()),
        other => Err(ApiError::UnsupportedMediaType(format!(
            "a job is submitted as application/json, not {}",
            other.unwrap_or("a body without Content-Type")
        ))),
    }
}

fn with_location(status: StatusCode, id: JobId, body: serde_json::Value) -> Response {
    let mut response = (status, Json(body)).into_response();
    let location = HeaderValue::from_str(&format!("/v1/jobs/{id}")).expect("ids are ASCII");
    response.headers_mut().insert(header::LOCATION, location);
    response
}

/// Submit a job
#[utoipa::path(
    post,
    path = "/v1/jobs",
    operation_id = "submitJob",
    params(params::IdempotencyKey),
    request_body(content = JobDocument, content_type = "application/json", example = example_job),
    responses(
        (
            status = 202,
            description = "Queued (or replayed, with Idempotent-Replayed: true)",
            body = JobResource,
            headers(("Location" = String)),
        ),
        answers::BadRequest,
        answers::PayloadTooLarge,
        answers::UnsupportedMediaType,
        answers::Unprocessable,
        answers::Internal,
        answers::Unavailable,
    ),
)]
// Validate, store and queue the job.
pub async fn submit(
    State(state): State<AppState>,
    caller: Caller,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    if state.is_draining() {
        return Err(ApiError::Unavailable("the service is shutting down".into()));
    }
    let body = body.map_err(|e| match e.status() {
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::PayloadTooLarge {
            limit: state.config.max_body_bytes,
        },
        _ => ApiError::Malformed(MalformedBody::new(e.body_text())),
    })?;
    require_json(&headers)?;
    let key = idempotency_key(&headers)?;
    let engine = state.engine.clone();
    let validated = tokio::task::spawn_blocking(move || engine.validate(&body))
        .await
        .map_err(|e| ApiError::Internal(format!("validation task: {e}")))?
        .map_err(|r| match r {
            EngineRejection::Malformed(m) => ApiError::Malformed(m),
            EngineRejection::Invalid(v) => ApiError::Validation(v),
        })?;
    let new = NewJob {
        id: JobId::new(),
        body_hash: Sha256::digest(validated.document.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
        document: validated.document,
        seed: validated.seed,
        planner: validated.planner,
        idempotency_key: key,
        owner: caller.owner().map(str::to_owned),
    };
    match state
        .store
        .submit_job(new, state.config.queue_capacity)
        .await?
    {
        SubmitOutcome::Created(record) => {
            state.wake.notify_one();
            tracing::info!(job = %record.id, owner = record.owner.as_deref(), "job queued");
            Ok(with_location(
                StatusCode::ACCEPTED,
                record.id,
                job_json(&record, None),
            ))
        }
        SubmitOutcome::Replayed(record) => {
            let mut r = with_location(StatusCode::ACCEPTED, record.id, job_json(&record, None));
            r.headers_mut()
                .insert("idempotent-replayed", HeaderValue::from_static("true"));
            Ok(r)
        }
        SubmitOutcome::KeyConflict { existing } => Err(ApiError::IdempotencyConflict { existing }),
        SubmitOutcome::KeyOfAnotherOwner => Err(ApiError::BadRequest(
            "Idempotency-Key is already in use by another client; choose another key".into(),
        )),
        SubmitOutcome::QueueFull { depth } => Err(ApiError::QueueFull {
            depth,
            retry_after_s: QUEUE_FULL_RETRY_S,
        }),
    }
}

/// Query of `GET /v1/jobs`.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only jobs in this state
    #[param(value_type = Option<JobState>)]
    status: Option<String>,
    /// RFC 3339 time
    #[param(value_type = Option<String>, format = DateTime)]
    created_after: Option<String>,
    /// RFC 3339 time
    #[param(value_type = Option<String>, format = DateTime)]
    created_before: Option<String>,
    /// Page size 1..100 (default 20)
    #[param(minimum = 1, maximum = 100)]
    limit: Option<u32>,
    /// next_cursor of the previous page
    #[param(value_type = Option<String>, format = "uuid")]
    cursor: Option<String>,
}

/// List jobs, newest first
#[utoipa::path(
    get,
    path = "/v1/jobs",
    operation_id = "listJobs",
    params(ListQuery),
    responses(
        (
            status = 200,
            description = "One page; `Link: <...>; rel=\"next\"` when there is another",
            body = JobList,
            headers(("Link" = String)),
        ),
        answers::BadRequest,
        answers::Internal,
        answers::Unavailable,
    ),
)]
// Newest first, filtered, one page.
pub async fn list(
    State(state): State<AppState>,
    caller: Caller,
    query: Result<Query<ListQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let status = match &q.status {
        None => None,
        Some(s) => Some(JobState::parse(s).ok_or_else(|| {
            ApiError::BadRequest(format!(
                "status: `{s}` is not one of queued, running, succeeded, failed, cancelled"
            ))
        })?),
    };
    let limit = q.limit.unwrap_or(DEFAULT_PAGE);
    if !(1..=MAX_PAGE).contains(&limit) {
        return Err(ApiError::BadRequest(format!(
            "limit: must be 1..={MAX_PAGE}"
        )));
    }
    let before_id = match &q.cursor {
        Some(c) => Some(c.parse::<JobId>().map_err(|_| {
            ApiError::BadRequest("cursor: not a cursor returned by this API".into())
        })?),
        None => None,
    };
    let filter = JobFilter {
        state: status,
        created_after: q
            .created_after
            .as_deref()
            .map(|t| parse_time("created_after", t))
            .transpose()?,
        created_before: q
            .created_before
            .as_deref()
            .map(|t| parse_time("created_before", t))
            .transpose()?,
        before_id,
        owner: caller.owner_filter().map(str::to_owned),
        limit: limit + 1,
    };
    let mut records = state.store.list_jobs(&filter).await?;
    let more = records.len() > limit as usize;
    records.truncate(limit as usize);
    let next_cursor = more
        .then(|| records.last().map(|r| r.id.to_string()))
        .flatten();
    let jobs = records.iter().map(|r| JobResource::of(r, None)).collect();
    let page = JobList {
        jobs,
        next_cursor: next_cursor.clone(),
    };
    let mut response = Json(page).into_response();
    if let Some(cursor) = next_cursor {
        let link = next_link(
            "/v1/jobs",
            &[
                ("status", q.status.clone()),
                ("created_after", q.created_after.clone()),
                ("created_before", q.created_before.clone()),
                ("limit", Some(limit.to_string())),
                ("cursor", Some(cursor)),
            ],
        );
        let value = HeaderValue::from_str(&link).map_err(|e| ApiError::Internal(e.to_string()))?;
        response.headers_mut().insert(header::LINK, value);
    }
    Ok(response)
}

/// Job status and progress
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}",
    operation_id = "getJob",
    params(params::JobId),
    responses(
        (status = 200, description = "The job", body = JobResource),
        answers::BadRequest,
        answers::NotFound,
        answers::Internal,
        answers::Unavailable,
    ),
)]
pub async fn get(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    let record = visible_job(&state, &caller, id).await?;
    let live = state
        .worker
        .running
        .subscribe(id)
        .and_then(|rx| rx.borrow().clone());
    Ok(Json(job_json(&record, live.as_ref())).into_response())
}

/// Cancel a job (cooperative, within one optimizer iteration)
#[utoipa::path(
    post,
    path = "/v1/jobs/{id}/cancel",
    operation_id = "cancelJob",
    params(params::JobId),
    responses(
        (status = 200, description = "A queued job, now cancelled", body = JobResource),
        (status = 202, description = "A running job, asked to stop", body = JobResource),
        answers::BadRequest,
        answers::NotFound,
        answers::Conflict,
        answers::Internal,
        answers::Unavailable,
    ),
)]
// A queued job is cancelled at once (200); a running one stops within one optimizer iteration
// (202); an ended one answers 409.
pub async fn cancel(
    State(state): State<AppState>,
    caller: Caller,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let id = parse_id(&id)?;
    // The owner of a job never changes, so checking it before the cancel is race-free.
    visible_job(&state, &caller, id).await?;
    match state.store.request_cancel(id).await? {
        CancelOutcome::NotFound => Err(ApiError::NotFound(format!("no job {id}"))),
        CancelOutcome::Cancelled(record) => Ok(Json(job_json(&record, None)).into_response()),
        CancelOutcome::Requested(record) => {
            state.worker.running.cancel(id, CancelReason::User);
            Ok((StatusCode::ACCEPTED, Json(job_json(&record, None))).into_response())
        }
        CancelOutcome::AlreadyFinished(record) => Err(ApiError::Conflict(format!(
            "job {id} already ended ({})",
            record.state.as_str()
        ))),
    }
}
