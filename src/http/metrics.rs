//! Prometheus metrics: HTTP requests (count and latency by method, route and status), jobs by
//! state and queue depth (read from the database at scrape time), job durations and planner
//! evaluations (recorded by the workers). One recorder per process.

use super::AppState;
use super::error::ApiError;
use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use std::sync::OnceLock;
use std::time::Instant;

const HTTP_BUCKETS_S: [f64; 12] = [
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 5.0,
];
const JOB_BUCKETS_S: [f64; 12] = [
    0.1, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 120.0, 300.0, 600.0, 1800.0,
];

/// The process-wide Prometheus recorder (installed on first use).
pub fn handle() -> PrometheusHandle {
    static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();
    HANDLE
        .get_or_init(|| {
            let builder = PrometheusBuilder::new()
                .set_buckets_for_metric(
                    Matcher::Full("mmplan_http_request_duration_seconds".into()),
                    &HTTP_BUCKETS_S,
                )
                .and_then(|b| {
                    b.set_buckets_for_metric(
                        Matcher::Full("mmplan_job_duration_seconds".into()),
                        &JOB_BUCKETS_S,
                    )
                })
                .expect("bucket lists are not empty");
            let recorder = builder.build_recorder();
            let handle = recorder.handle();
            if metrics::set_global_recorder(recorder).is_err() {
                tracing::warn!("another metrics recorder is installed; /metrics will be sparse");
            }
            handle
        })
        .clone()
}

/// Middleware recording `mmplan_http_requests_total` and
/// `mmplan_http_request_duration_seconds` by method, matched route and status.
pub async fn record_http(request: Request, next: Next) -> Response {
    let started = Instant::now();
    let method = request.method().as_str().to_owned();
    let route = request
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| p.as_str().to_owned());
    let response = next.run(request).await;
    let status = response.status().as_u16().to_string();
    let labels = [("method", method), ("route", route), ("status", status)];
    metrics::counter!("mmplan_http_requests_total", &labels).increment(1);
    metrics::histogram!("mmplan_http_request_duration_seconds", &labels)
        .record(started.elapsed().as_secs_f64());
    response
}

/// Longest `/metrics` waits for the figures it reads from the database.
const DATABASE_FIGURES_TIMEOUT: std::time::Duration = std::time::Duration::from_millis(900);

/// Prometheus metrics
#[utoipa::path(
    get,
    path = "/metrics",
    operation_id = "metrics",
    responses((
        status = 200,
        description = "Prometheus text format",
        body = String,
        content_type = "text/plain",
    )),
)]
// The Prometheus text format. Also while the storage is unavailable: the figures read from the
// database then keep their last values, and `mmplan_storage_available` is 0.
pub async fn prometheus(State(state): State<AppState>) -> Result<Response, ApiError> {
    let store = &state.store;
    let figures = async {
        let by_state = store.jobs_by_state().await?;
        let depth = store.queue_depth().await?;
        Ok::<_, crate::store::StoreError>((by_state, depth))
    };
    match tokio::time::timeout(DATABASE_FIGURES_TIMEOUT, figures).await {
        Ok(Ok((by_state, depth))) => {
            for (job_state, n) in by_state {
                metrics::gauge!("mmplan_jobs", "state" => job_state.as_str()).set(n as f64);
            }
            metrics::gauge!("mmplan_queue_depth").set(depth as f64);
        }
        Ok(Err(e)) => match e.unavailable() {
            Some(kind) => store.health().failed(kind),
            None => return Err(e.into()),
        },
        Err(_) => store.health().failed(crate::store::Unavailable::Timeout),
    }
    metrics::gauge!("mmplan_queue_capacity").set(state.config.queue_capacity as f64);
    state.metrics.run_upkeep();
    let mut response = state.metrics.render().into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    Ok(response)
}
