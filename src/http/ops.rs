//! Health (`/livez`, `/readyz`) and the energy aggregates of `/v1/metrics/energy`.

use super::AppState;
use super::describe::answers;
use super::error::ApiError;
use super::jobs::resource::parse_time;
use crate::store::{EnergyAggregate, EnergyWindow, Unavailable};
use axum::Json;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use serde::{Deserialize, Serialize};
use std::time::Duration;
use utoipa::{IntoParams, ToSchema};

/// Liveness
#[utoipa::path(
    get,
    path = "/livez",
    operation_id = "livez",
    responses((status = 200, description = "Alive", body = Health)),
)]
// The process answers.
pub async fn livez() -> Json<Health> {
    Json(Health::Ok)
}

/// The answer of `/livez` (`ok`) and `/readyz` (`ready`).
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(tag = "status", rename_all = "lowercase")]
pub enum Health {
    Ok,
    Ready,
}

/// Longest a readiness check waits for the database: under the 3 s of a typical probe.
const READY_TIMEOUT: Duration = Duration::from_millis(900);

/// Readiness: accepting jobs and the database answers
#[utoipa::path(
    get,
    path = "/readyz",
    operation_id = "readyz",
    responses((status = 200, description = "Ready", body = Health), answers::NotReady),
)]
// Accepting jobs and the database answers within `READY_TIMEOUT`; while the storage is marked
// unavailable, a write must also commit. 503 `shutting-down` while draining,
// 503 `storage-unavailable` otherwise.
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    if state.is_draining() {
        return Err(ApiError::Unavailable("the service is shutting down".into()));
    }
    let store = &state.store;
    let check = async {
        store.queue_depth().await?;
        if store.health().failing().is_some() {
            store.probe_write().await?;
            store.health().recovered();
        }
        Ok::<_, crate::store::StoreError>(())
    };
    match tokio::time::timeout(READY_TIMEOUT, check).await {
        Ok(Ok(())) => Ok(Json(Health::Ready)),
        Ok(Err(e)) => Err(match ApiError::from(e) {
            storage @ ApiError::StorageUnavailable(_) => storage,
            // Any other failure of the database is also a reason not to take traffic.
            _ => ApiError::StorageUnavailable(Unavailable::Io),
        }),
        Err(_) => Err(ApiError::StorageUnavailable(Unavailable::Timeout)),
    }
}

/// Query of `GET /v1/metrics/energy`.
#[derive(Debug, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct EnergyQuery {
    /// RFC 3339, inclusive
    #[param(value_type = Option<String>, format = DateTime)]
    from: Option<String>,
    /// RFC 3339, exclusive
    #[param(value_type = Option<String>, format = DateTime)]
    to: Option<String>,
    /// Only this planner
    planner: Option<String>,
}

/// Energy aggregates over a time window
#[utoipa::path(
    get,
    path = "/v1/metrics/energy",
    operation_id = "energyMetrics",
    params(EnergyQuery),
    responses(
        (
            status = 200,
            description = "Aggregates over succeeded jobs (also as SQL view energy_dashboard)",
            body = EnergyReport,
        ),
        answers::BadRequest,
        answers::Internal,
        answers::Unavailable,
    ),
)]
// Aggregates over jobs that succeeded in `[from, to)` (RFC 3339; either end may be left open).
pub async fn energy(
    State(state): State<AppState>,
    query: Result<Query<EnergyQuery>, QueryRejection>,
) -> Result<Json<EnergyReport>, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let window = EnergyWindow {
        from: q
            .from
            .as_deref()
            .map(|t| parse_time("from", t))
            .transpose()?,
        to: q.to.as_deref().map(|t| parse_time("to", t)).transpose()?,
        planner: q.planner,
    };
    if let (Some(from), Some(to)) = (&window.from, &window.to)
        && from > to
    {
        return Err(ApiError::BadRequest("from: must not be after to".into()));
    }
    let aggregate = state.store.energy_aggregate(&window).await?;
    Ok(Json(EnergyReport {
        aggregate,
        window: EnergyWindowEcho {
            from: window.from,
            to: window.to,
            planner: window.planner,
        },
    }))
}

/// The answer of `GET /v1/metrics/energy`: the aggregates and the window they cover.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EnergyReport {
    #[serde(flatten)]
    pub aggregate: EnergyAggregate,
    pub window: EnergyWindowEcho,
}

/// The window of an energy report, as given (in the stored time format); `null` is open.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EnergyWindowEcho {
    pub from: Option<String>,
    pub to: Option<String>,
    pub planner: Option<String>,
}
