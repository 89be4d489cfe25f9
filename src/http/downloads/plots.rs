//! `GET /v1/jobs/{id}/plots/{name}`: the SVG plots of a succeeded job (`top-view.svg`,
//! `energy.svg`, `motion.svg`, `convergence.svg`, `pareto.svg`; see [`crate::render::plots`]),
//! rendered from its plan record, with a strong ETag, `If-None-Match` → 304 and gzip, like the
//! other downloads.

use super::results::DownloadRequest;
use crate::http::describe::{answers, bodies, params};
use crate::http::error::ApiError;
use crate::http::jobs::resource::parse_id;
use crate::plots::PlotError;
use crate::render::plots::{CONVERGENCE_SVG, PARETO_SVG, PLOTS, SVG_MEDIA_TYPE, plot as draw};
use crate::store::JobId;
use axum::extract::Path;
use axum::response::Response;

/// An SVG plot of a succeeded job, rendered when it was planned
///
/// top-view.svg: workspace, walls, obstacles, tasks, the platform footprint at every stop, centre and wheel paths. energy.svg: cumulative energy over time, arm and platform (an optimizer job also draws its benchmark plan). motion.svg: joint rates, platform speed and yaw rate, platform acceleration and yaw acceleration over time, with each limit the robot document states (robot.limits) drawn and the unbounded ones named. convergence.svg: optimizer jobs only (a benchmark job answers 404). pareto.svg: the energy–cycle-time curve, for jobs that ask for it (planner.pareto_points; others answer 404). A plot that could not be drawn answers 404 with type urn:mmplan:problem:plot-not-rendered and the reason; the job itself still succeeded.
#[utoipa::path(
    get,
    path = "/v1/jobs/{id}/plots/{name}",
    operation_id = "getPlot",
    params(
        params::JobId,
        ("name" = inline(PlotName), Path),
        params::Conditional,
    ),
    responses(
        (
            status = 200,
            description = "The plot",
            body = inline(bodies::Svg),
            content_type = "image/svg+xml",
            headers(("ETag" = String, description = "Strong ETag of the representation")),
        ),
        answers::Download,
    ),
)]
// 400 for a malformed id, 404 for an unknown plot name, an unknown job (or another client's)
// or a plot the job does not have, 409 while the job has not succeeded.
pub async fn plot(
    request: DownloadRequest,
    Path((raw_id, name)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    parse_id(&raw_id)?;
    let Some(&plot_name) = PLOTS.iter().find(|p| **p == name) else {
        return Err(ApiError::NotFound(format!(
            "no plot named `{name}`; the plots are {}",
            PLOTS.join(", ")
        )));
    };
    // A render that fails is not kept: a job without the plot answers 404 every time.
    let variant = (plot_name, None);
    request
        .send(&raw_id, variant, SVG_MEDIA_TYPE, move |id, r| {
            match draw(r, plot_name) {
                Some(Ok(svg)) => Ok(svg.into_bytes()),
                Some(Err(e)) => Err(not_drawn(id, plot_name, &e)),
                None => Err(missing(id, plot_name)),
            }
        })
        .await
}

/// The names of the plots, the `{name}` of the path.
struct PlotName;

impl utoipa::PartialSchema for PlotName {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        crate::http::describe::one_of_names(&PLOTS)
    }
}

impl utoipa::ToSchema for PlotName {}

/// The problem answered for a plot that job `id` does not have.
fn missing(id: JobId, name: &str) -> ApiError {
    ApiError::NotFound(if name == PARETO_SVG {
        format!(
            "job {id} has no energy–cycle-time curve: its document did not ask for one \
             (planner.pareto_points)"
        )
    } else if name == CONVERGENCE_SVG {
        format!(
            "job {id} was planned by the benchmark planner: no optimization ran, so it has no \
             convergence plot"
        )
    } else {
        format!("job {id} has no {name} plot")
    })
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
