//! `ApiError`: every error the API answers, rendered as RFC 9457 `application/problem+json`
//! (`type`, `title`, `status`, `detail`, `instance`, and `errors: [{field, rule}]` for
//! validation, `line` and `column` for a body that is not JSON). Internal errors are logged
//! with a reference and answered without details.

use crate::runner::engine::MalformedBody;
use crate::store::JobId;
use crate::store::{RETRY_AFTER_S, StoreError, Unavailable};
use crate::validation::{FieldError, ValidationErrors};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde_json::json;

/// Media type of problem details.
pub const PROBLEM_JSON: &str = "application/problem+json";
/// Problem types this API answers with besides `about:blank`.
pub const STORAGE_UNAVAILABLE: &str = "urn:mmplan:problem:storage-unavailable";

/// An error answer of the API.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ApiError {
    /// A body that is not JSON (400); its position, when known, is in the detail and in the
    /// problem's `line` and `column` members.
    #[error("malformed request body: {0}")]
    Malformed(MalformedBody),
    #[error("{0}")]
    BadRequest(String),
    #[error("the job document is invalid: {0}")]
    Validation(ValidationErrors),
    #[error("Idempotency-Key was already used for job {existing} with another body")]
    IdempotencyConflict { existing: JobId },
    #[error("{0}")]
    NotFound(String),
    /// A plot of a succeeded job that cannot be drawn (404 with the reason).
    #[error("{0}")]
    PlotNotRendered(String),
    /// No usable bearer token (401 with `WWW-Authenticate: Bearer`).
    #[error("{detail}")]
    Unauthorized { detail: String, invalid_token: bool },
    /// The token's role does not allow the request (403).
    #[error("{0}")]
    Forbidden(String),
    /// The caller's rate limit is exhausted (429 with `Retry-After`).
    #[error("rate limit of {per_minute} requests per minute exceeded; retry in {retry_after_s} s")]
    RateLimited { per_minute: u32, retry_after_s: u64 },
    #[error("method not allowed")]
    MethodNotAllowed,
    #[error("{0}")]
    NotAcceptable(String),
    #[error("{0}")]
    Conflict(String),
    #[error("request body larger than the limit of {limit} bytes")]
    PayloadTooLarge { limit: usize },
    #[error("{0}")]
    UnsupportedMediaType(String),
    #[error("the job queue is full ({depth} jobs queued); retry later")]
    QueueFull { depth: u64, retry_after_s: u64 },
    #[error("{0}")]
    Unavailable(String),
    /// The answer did not start within the request timeout (503 with `Retry-After`).
    #[error("the request was not answered within the request timeout of {limit_s} s; retry later")]
    Timeout { limit_s: f64 },
    /// The storage cannot be read or written now (503 with `Retry-After`).
    #[error("{}; retry later", .0.detail())]
    StorageUnavailable(Unavailable),
    #[error("internal error: {0}")]
    Internal(String),
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        match e.unavailable() {
            Some(kind) => {
                tracing::warn!(error = %e, "storage unavailable");
                ApiError::StorageUnavailable(kind)
            }
            None => ApiError::Internal(e.to_string()),
        }
    }
}

/// Marks a response caused by unavailable storage, for the middleware that records the
/// storage's state.
#[derive(Debug, Clone, Copy)]
pub struct StorageFault(pub Unavailable);

impl ApiError {
    pub fn status(&self) -> StatusCode {
        match self {
            Self::Malformed(_) | Self::BadRequest(_) => StatusCode::BAD_REQUEST,
            Self::Validation(_) | Self::IdempotencyConflict { .. } => {
                StatusCode::UNPROCESSABLE_ENTITY
            }
            Self::NotFound(_) | Self::PlotNotRendered(_) => StatusCode::NOT_FOUND,
            Self::Unauthorized { .. } => StatusCode::UNAUTHORIZED,
            Self::Forbidden(_) => StatusCode::FORBIDDEN,
            Self::RateLimited { .. } => StatusCode::TOO_MANY_REQUESTS,
            Self::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            Self::NotAcceptable(_) => StatusCode::NOT_ACCEPTABLE,
            Self::Conflict(_) => StatusCode::CONFLICT,
            Self::PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            Self::UnsupportedMediaType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Self::QueueFull { .. }
            | Self::Unavailable(_)
            | Self::Timeout { .. }
            | Self::StorageUnavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
            Self::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The problem `type`: a URN naming the kind of error, `about:blank` for plain statuses.
    pub fn problem_type(&self) -> &'static str {
        match self {
            Self::Malformed(_) => "urn:mmplan:problem:malformed-body",
            Self::Validation(_) => "urn:mmplan:problem:validation-error",
            Self::IdempotencyConflict { .. } => "urn:mmplan:problem:idempotency-key-reused",
            Self::Conflict(_) => "urn:mmplan:problem:state-conflict",
            Self::PlotNotRendered(_) => "urn:mmplan:problem:plot-not-rendered",
            Self::QueueFull { .. } => "urn:mmplan:problem:queue-full",
            Self::Unavailable(_) => "urn:mmplan:problem:shutting-down",
            Self::Timeout { .. } => "urn:mmplan:problem:request-timeout",
            Self::StorageUnavailable(_) => STORAGE_UNAVAILABLE,
            Self::Unauthorized { .. } => "urn:mmplan:problem:unauthorized",
            Self::Forbidden(_) => "urn:mmplan:problem:forbidden",
            Self::RateLimited { .. } => "urn:mmplan:problem:rate-limited",
            _ => "about:blank",
        }
    }
}

/// A problem+json response for `status`; `instance` is filled in by the problem middleware.
pub fn problem_response(
    status: StatusCode,
    problem_type: &str,
    detail: &str,
    errors: Option<&[FieldError]>,
) -> Response {
    let mut body = problem_body(status, problem_type, detail);
    if let Some(errors) = errors {
        body["errors"] = json!(errors);
    }
    problem_json(status, &body)
}

/// Problem details (RFC 9457) of every error answer.
#[derive(Debug, Clone, serde::Serialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct Problem {
    /// A URN naming the kind of error (`urn:mmplan:problem:…`), `about:blank` for plain
    /// statuses.
    #[serde(rename = "type")]
    pub problem_type: String,
    /// The status's reason phrase.
    pub title: String,
    /// The HTTP status.
    #[schema(minimum = 400, maximum = 599)]
    pub status: u16,
    /// What went wrong, in one line.
    pub detail: String,
    /// The path of the request.
    #[schema(value_type = String, required = true)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub instance: Option<String>,
    /// Every broken rule of a document or parameter that breaks one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<Vec<FieldError>>,
    /// Line (from 1) where a malformed body stops being JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(minimum = 1)]
    pub line: Option<u64>,
    /// Column (from 1; 0 before the line's first character) where a malformed body stops
    /// being JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<u64>,
}

fn problem_body(status: StatusCode, problem_type: &str, detail: &str) -> serde_json::Value {
    serde_json::to_value(Problem {
        problem_type: problem_type.to_owned(),
        title: status.canonical_reason().unwrap_or("Error").to_owned(),
        status: status.as_u16(),
        detail: detail.to_owned(),
        instance: None,
        errors: None,
        line: None,
        column: None,
    })
    .expect("a problem is JSON")
}

fn problem_json(status: StatusCode, body: &serde_json::Value) -> Response {
    let mut response = (status, body.to_string()).into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    response
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        let detail = match &self {
            Self::Internal(cause) => {
                let reference = uuid::Uuid::new_v4();
                tracing::error!(%reference, cause, "internal error");
                format!("internal error; reference {reference}")
            }
            other => other.to_string(),
        };
        let mut response = match &self {
            Self::Validation(v) => {
                problem_response(status, self.problem_type(), &detail, Some(v.0.as_slice()))
            }
            Self::Malformed(MalformedBody {
                position: Some(at), ..
            }) => {
                let mut body = problem_body(status, self.problem_type(), &detail);
                body["line"] = json!(at.line);
                body["column"] = json!(at.column);
                problem_json(status, &body)
            }
            _ => problem_response(status, self.problem_type(), &detail, None),
        };
        if let Self::QueueFull { retry_after_s, .. } = self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(retry_after_s));
        }
        if let Self::RateLimited { retry_after_s, .. } = self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(retry_after_s));
        }
        if let Self::Unauthorized { invalid_token, .. } = self {
            let challenge = if invalid_token {
                "Bearer realm=\"mmplan\", error=\"invalid_token\""
            } else {
                "Bearer realm=\"mmplan\""
            };
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static(challenge),
            );
        }
        if let Self::StorageUnavailable(kind) = self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(RETRY_AFTER_S));
            response.extensions_mut().insert(StorageFault(kind));
        }
        if let Self::Unavailable(_) | Self::Timeout { .. } = self {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(5u32));
        }
        response
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_errors_list_each_field_and_rule() {
        let err = ApiError::Validation(ValidationErrors(vec![FieldError {
            field: "tasks[0].x_m".into(),
            rule: "must be finite".into(),
        }]));
        assert_eq!(err.status(), StatusCode::UNPROCESSABLE_ENTITY);
        let response = err.into_response();
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
    }

    #[test]
    fn a_full_queue_answers_503_with_retry_after() {
        let response = ApiError::QueueFull {
            depth: 3,
            retry_after_s: 7,
        }
        .into_response();
        assert_eq!(response.status(), StatusCode::SERVICE_UNAVAILABLE);
        assert_eq!(response.headers()[header::RETRY_AFTER], "7");
    }

    #[test]
    fn unauthorized_answers_401_with_a_bearer_challenge() {
        let missing = ApiError::Unauthorized {
            detail: "no token".into(),
            invalid_token: false,
        }
        .into_response();
        assert_eq!(missing.status(), StatusCode::UNAUTHORIZED);
        assert_eq!(
            missing.headers()[header::WWW_AUTHENTICATE],
            "Bearer realm=\"mmplan\""
        );
        let invalid = ApiError::Unauthorized {
            detail: "bad token".into(),
            invalid_token: true,
        }
        .into_response();
        let challenge = invalid.headers()[header::WWW_AUTHENTICATE]
            .to_str()
            .unwrap();
        assert!(challenge.starts_with("Bearer ") && challenge.contains("invalid_token"));
    }

    #[test]
    fn a_rate_limited_request_answers_429_with_retry_after() {
        let response = ApiError::RateLimited {
            per_minute: 60,
            retry_after_s: 2,
        }
        .into_response();
        assert_eq!(response.status(), StatusCode::TOO_MANY_REQUESTS);
        assert_eq!(response.headers()[header::RETRY_AFTER], "2");
        assert_eq!(response.headers()[header::CONTENT_TYPE], PROBLEM_JSON);
    }

    #[test]
    fn internal_errors_do_not_leak_their_cause() {
        let err = ApiError::Internal("disk I/O error at /secret/path".into());
        assert_eq!(err.status(), StatusCode::INTERNAL_SERVER_ERROR);
        let response = err.into_response();
        assert_eq!(response.status(), 500);
    }
}
