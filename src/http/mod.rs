//! The HTTP API (axum 0.8): routes under `/v1` plus health, metrics and the dashboard (`/`).
//! Every route is registered from its handler's OpenAPI declaration (`#[utoipa::path]`,
//! collected by `utoipa_axum`'s `routes!`), so the router and the operations of
//! `openapi/openapi.json` come from one list, [`api`]. Every route but the event stream answers
//! within the configured request timeout. Every error answer is `application/problem+json`:
//! handlers return [`ApiError`], and a middleware turns any other error response (from axum
//! rejections, for instance) into problem details and fills in `instance`. Access control
//! (tokens, roles, rate limits) is the middleware of [`auth`].

pub mod auth;
mod dashboard;
mod describe;
pub mod downloads;
pub mod error;
mod jobs;
pub mod metrics;
pub mod openapi;
mod ops;
mod state;

pub use error::{ApiError, PROBLEM_JSON};
pub use state::{AppState, HttpConfig};

use axum::Router;
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use std::time::Duration;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

/// Every route with its OpenAPI operation, one `routes!` per path. Every route but the event
/// stream is answered within `request_timeout` (503 `request-timeout` after it); the stream
/// lasts as long as its job.
fn api(request_timeout: Duration) -> OpenApiRouter<AppState> {
    let answered = OpenApiRouter::with_openapi(openapi::Components::openapi())
        .routes(routes!(jobs::endpoints::submit, jobs::endpoints::list))
        .routes(routes!(jobs::endpoints::get))
        .routes(routes!(jobs::endpoints::cancel))
        .routes(routes!(downloads::results::plan))
        .routes(routes!(downloads::results::trajectory))
        .routes(routes!(downloads::results::motion))
        .routes(routes!(downloads::results::history))
        .routes(routes!(downloads::results::pareto))
        .routes(routes!(downloads::plots::plot))
        .routes(routes!(downloads::vda5050::order))
        .routes(routes!(ops::energy))
        .routes(routes!(ops::livez))
        .routes(routes!(ops::readyz))
        .routes(routes!(metrics::prometheus))
        .routes(routes!(dashboard::page))
        .route_layer(middleware::from_fn_with_state(request_timeout, time_limit));
    let streamed = OpenApiRouter::default().routes(routes!(jobs::events::events));
    answered.merge(streamed)
}

/// Every (method, path template) the router serves.
pub fn route_table() -> Vec<(String, String)> {
    openapi::operations(api(Duration::MAX).into_openapi())
}

/// The OpenAPI document of the router, as written to `openapi/openapi.json`.
pub fn openapi_document_text() -> String {
    openapi::document_text(api(Duration::MAX).into_openapi())
}

/// The router of the service.
pub fn router(state: AppState) -> Router {
    let limit = state.config.max_body_bytes;
    let (routes, _) = api(state.config.request_timeout).split_for_parts();
    routes
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(limit))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            auth::access_control,
        ))
        .layer(middleware::from_fn(problem_details))
        .layer(middleware::from_fn_with_state(
            state.clone(),
            record_storage_faults,
        ))
        .layer(trace_layer())
        .layer(middleware::from_fn(metrics::record_http))
        .with_state(state)
}

/// The request timeout: a handler that has not produced its answer (status and headers)
/// within `limit` is dropped and answered 503 `request-timeout`. Sending the body of an answer
/// is not limited.
async fn time_limit(State(limit): State<Duration>, request: Request, next: Next) -> Response {
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => ApiError::Timeout {
            limit_s: limit.as_secs_f64(),
        }
        .into_response(),
    }
}

/// Request logging: method, URI path and query, version (never headers, so never the
/// `Authorization` token), then status and latency.
fn trace_layer() -> tower_http::trace::TraceLayer<
    tower_http::classify::SharedClassifier<tower_http::classify::ServerErrorsAsFailures>,
> {
    tower_http::trace::TraceLayer::new_for_http()
        .make_span_with(tower_http::trace::DefaultMakeSpan::new().include_headers(false))
        .on_response(tower_http::trace::DefaultOnResponse::new().include_headers(false))
}

/// A request that failed because the storage is unavailable marks it so (for `/readyz` and
/// `/metrics`).
async fn record_storage_faults(
    State(state): State<AppState>,
    request: Request,
    next: Next,
) -> Response {
    let response = next.run(request).await;
    if let Some(error::StorageFault(kind)) = response.extensions().get() {
        state.store.health().failed(*kind);
    }
    response
}

async fn not_found(request: Request) -> ApiError {
    ApiError::NotFound(format!("no resource at {}", request.uri().path()))
}

async fn method_not_allowed() -> ApiError {
    ApiError::MethodNotAllowed
}

/// Make every 4xx/5xx answer problem+json, with `instance` set to the request path.
async fn problem_details(request: Request, next: Next) -> Response {
    let instance = request.uri().path().to_owned();
    let response = next.run(request).await;
    let status = response.status();
    if !(status.is_client_error() || status.is_server_error()) {
        return response;
    }
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes() == PROBLEM_JSON.as_bytes());
    let (mut parts, body) = response.into_parts();
    let bytes = axum::body::to_bytes(body, 1 << 16)
        .await
        .unwrap_or_default();
    let parsed = is_problem
        .then(|| serde_json::from_slice::<serde_json::Value>(&bytes).ok())
        .flatten();
    let mut problem = match parsed {
        Some(p) => p,
        None => {
            let text = String::from_utf8_lossy(&bytes);
            let detail: String = text.trim().chars().take(500).collect();
            let fallback = error::problem_response(status, "about:blank", &detail, None);
            let bytes = axum::body::to_bytes(fallback.into_body(), 1 << 16)
                .await
                .unwrap_or_default();
            serde_json::from_slice(&bytes).unwrap_or_default()
        }
    };
    problem["instance"] = serde_json::Value::String(instance);
    parts
        .headers
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, Body::from(problem.to_string())).into_response()
}
