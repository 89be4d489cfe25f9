//! `GET /v1/jobs/{id}/plots/{name}`: the SVG plots of a succeeded job (`top-view.svg`,
//! `energy.svg`, `motion.svg`, `convergence.svg`, `pareto.svg`; see [`crate::render::plots`]),
//! rendered from its plan record, with a strong ETag, `If-None-Match` → 304 and gzip, like the
//! other downloads.

use super::AppState;
use super::error::ApiError;
use super::error::ApiError as E;
use super::resource::parse_id;
use super::results::require_succeeded;
use crate::auth::Caller;
use crate::plots::PlotError;
use crate::render::plots::{
    CONVERGENCE_SVG, PARETO_SVG, PLOTS, SVG_MEDIA_TYPE, has_plot, plot as draw,
};
use crate::store::JobId;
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
    let plan = state.downloads.record(&state.store, id).await?;
    if !has_plot(&plan, plot_name) {
        return Err(ApiError::NotFound(if plot_name == PARETO_SVG {
            format!(
                "job {id} has no energy–cycle-time curve: its document did not ask for one \
                 (planner.pareto_points)"
            )
        } else if plot_name == CONVERGENCE_SVG {
            format!(
                "job {id} was planned by the benchmark planner: no optimization ran, so it has \
                 no convergence plot"
            )
        } else {
            format!("job {id} has no {name} plot")
        }));
    }
    let svg = state
        .downloads
        .rendered(
            &state.store,
            id,
            plot_name,
            SVG_MEDIA_TYPE,
            move |r| match draw(r, plot_name) {
                Some(Ok(svg)) => Ok(svg.into_bytes()),
                Some(Err(e)) => Err(not_drawn(id, plot_name, &e)),
                None => Err(E::NotFound(format!("job {id} has no {plot_name} plot"))),
            },
        )
        .await?;
    Ok(svg.respond(&headers))
}

/// The problem answered for a plot that cannot be drawn (the plan itself is fine).
fn not_drawn(id: JobId, name: &str, e: &PlotError) -> ApiError {
    ApiError::PlotNotRendered(format!("the {name} plot of job {id} cannot be drawn: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_that_cannot_be_drawn_is_a_not_found_problem_naming_the_plot_and_the_cause() {
        let e = PlotError::Drawing {
            plot: "energy",
            message: "the backend ran out of ink".into(),
        };
        let problem = not_drawn(JobId::new(), "energy.svg", &e);
        assert_eq!(problem.status(), axum::http::StatusCode::NOT_FOUND);
        let text = problem.to_string();
        assert!(
            text.contains("energy.svg") && text.contains("ran out of ink"),
            "{text}"
        );
    }
}
