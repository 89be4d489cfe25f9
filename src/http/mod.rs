//! The HTTP API (axum 0.8): routes under `/v1` plus health, metrics and the dashboard (`/`). Every route is
//! registered through [`routes`], which also yields the route table that the OpenAPI test
//! compares with `openapi/openapi.json`. Every error answer is `application/problem+json`:
//! handlers return [`ApiError`], and a middleware turns any other error response (from axum
//! rejections, for instance) into problem details and fills in `instance`. Access control
//! (tokens, roles, rate limits) is the middleware of [`auth`].

pub mod auth;
mod dashboard;
pub mod download_cache;
pub mod error;
mod events;
mod jobs;
pub mod metrics;
mod negotiate;
pub mod openapi;
mod ops;
mod pagination;
mod plots;
mod resource;
mod results;
mod state;
mod vda5050;

pub use error::{ApiError, PROBLEM_JSON};
pub use state::{AppState, HttpConfig};

use axum::Router;
use axum::body::Body;
use axum::extract::{DefaultBodyLimit, Request};
use axum::handler::Handler;
use axum::http::{HeaderValue, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{MethodFilter, MethodRouter};
use std::collections::BTreeMap;

/// Routes being registered, with their table.
#[derive(Default)]
struct Routes {
    paths: BTreeMap<&'static str, MethodRouter<AppState>>,
    table: Vec<(&'static str, &'static str)>,
}

impl Routes {
    fn add<H, T>(mut self, method: &'static str, path: &'static str, handler: H) -> Self
    where
        H: Handler<T, AppState>,
        T: 'static,
    {
        let filter = match method {
            "GET" => MethodFilter::GET,
            "POST" => MethodFilter::POST,
            other => panic!("unsupported method {other} in the route table"),
        };
        let methods = self.paths.remove(path).unwrap_or_default();
        self.paths.insert(path, methods.on(filter, handler));
        self.table.push((method, path));
        self
    }
}

fn routes() -> Routes {
    Routes::default()
        .add("POST", "/v1/jobs", jobs::submit)
        .add("GET", "/v1/jobs", jobs::list)
        .add("GET", "/v1/jobs/{id}", jobs::get)
        .add("GET", "/v1/jobs/{id}/events", events::events)
        .add("POST", "/v1/jobs/{id}/cancel", jobs::cancel)
        .add("GET", "/v1/jobs/{id}/plan", results::plan)
        .add("GET", "/v1/jobs/{id}/trajectory", results::trajectory)
        .add("GET", "/v1/jobs/{id}/motion", results::motion)
        .add("GET", "/v1/jobs/{id}/history", results::history)
        .add("GET", "/v1/jobs/{id}/pareto", results::pareto)
        .add("GET", "/v1/jobs/{id}/plots/{name}", plots::plot)
        .add("GET", "/v1/jobs/{id}/vda5050", vda5050::order)
        .add("GET", "/v1/metrics/energy", ops::energy)
        .add("GET", "/livez", ops::livez)
        .add("GET", "/readyz", ops::readyz)
        .add("GET", "/metrics", metrics::prometheus)
        .add("GET", "/", dashboard::page)
}

/// Every (method, path template) the router serves.
pub fn route_table() -> Vec<(&'static str, &'static str)> {
    routes().table
}

/// The router of the service.
pub fn router(state: AppState) -> Router {
    let limit = state.config.max_body_bytes;
    let mut router = Router::new();
    for (path, methods) in routes().paths {
        router = router.route(path, methods);
    }
    router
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
    axum::extract::State(state): axum::extract::State<AppState>,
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
