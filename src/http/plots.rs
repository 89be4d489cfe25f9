//! `GET /v1/jobs/{id}/plots/{name}`: the SVG plots rendered when the job was planned
//! (`top-view.svg`, `energy.svg`, `convergence.svg`; see [`crate::jobs::artifacts`]), with
//! a strong ETag, `If-None-Match` → 304 and gzip, like the other downloads.

use super::AppState;
use super::error::ApiError;
use super::resource::parse_id;
use super::results::require_succeeded;
use crate::auth::Caller;
use crate::jobs::artifacts::{CONVERGENCE_SVG, PLOTS, SVG_MEDIA_TYPE, failure_name};
use axum::extract::{Path, State};
use axum::http::HeaderMap;
use axum::response::Response;

/// `GET /v1/jobs/{id}/plots/{name}`.
///
/// 400 for a malformed id, 404 for an unknown plot name, an unknown job (or another client's)
/// or a plot the job does not have, 409 while the job has not succeeded.
pub async fn plot(
    State(state): State<AppState>,
    caller: Caller,
    Path((raw_id, name)): Path<(String, String)>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    parse_id(&raw_id)?;
    let Some(&plot_name) = PLOTS.iter().find(|p| **p == name) else {
        return Err(ApiError::NotFound(format!(
            "no plot named `{name}`; the plots are {}",
            PLOTS.join(", ")
        )));
    };
    let record = require_succeeded(&state, &caller, &raw_id).await?;
    let id = record.id;
    let svg = state
        .downloads
        .get_if_present(id, plot_name, SVG_MEDIA_TYPE, async {
            Ok(state.store.artifact(id, plot_name).await?.map(|a| a.body))
        })
        .await?;
    if let Some(svg) = svg {
        return Ok(svg.respond(&headers));
    }
    if let Some(error) = state.store.artifact(id, &failure_name(&name)).await? {
        let reason = String::from_utf8_lossy(&error.body);
        return Err(ApiError::PlotNotRendered(format!(
            "the {name} plot of job {id} could not be drawn when it was planned: {reason}"
        )));
    }
    Err(ApiError::NotFound(
        if name == CONVERGENCE_SVG && record.planner == "benchmark" {
            format!(
                "job {id} was planned by the benchmark planner: no optimization ran, so it has \
             no convergence plot"
            )
        } else {
            format!("job {id} has no {name} plot (its planner renders none)")
        },
    ))
}
