//! The files a finished plan keeps besides its plan, trajectory and history, rendered on the
//! planning (rayon) thread and served by name (`GET /v1/jobs/{id}/plots/{name}`,
//! `GET /v1/jobs/{id}/vda5050`):
//!
//! - [`TOP_VIEW_SVG`]: the workspace from above with the footprint at every stop (Figure 5.4);
//! - [`ENERGY_SVG`]: cumulative energy over time, arm vs platform; an optimizer job draws its
//!   benchmark plan next to the optimized one (Figures 5.5–5.6), a benchmark job its one plan;
//! - [`CONVERGENCE_SVG`]: optimizer jobs only (Figures 5.3, 5.9) — a benchmark job ran no
//!   optimization and has no convergence plot;
//! - [`PLAN_MODEL_JSON`]: the domain [`Plan`] without its samples (stops, segments with their
//!   sample ranges, energies); with the samples rebuilt from the stored trajectory
//!   ([`super::trajectory::TrajectoryTable::to_samples`]) it is what the VDA 5050 order is
//!   generated from per request (fresh header id and timestamp). Keeping the samples once, in
//!   the trajectory, halves what a finished job writes (hundreds of kB less per plan).
//!
//! A plot that cannot be drawn does not fail the job (the plan and trajectory are what the
//! robot needs): the plot is left out and `<name>.error` (text/plain) records why, so the plot
//! endpoint answers a problem naming the cause. The plan model is needed for the export and is
//! checked by the engine before this runs, so failing to serialise it fails the job.

use super::engine::{Artifact, PlanFailure};
use crate::job::Job;
use crate::planning::Plan;
use crate::planning::optimized::ConvergenceHistory;
use crate::plots::{PlotError, convergence, energy_over_time, top_view};

/// Top view of the workspace, stops and paths.
pub const TOP_VIEW_SVG: &str = "top-view.svg";
/// Cumulative energy over time.
pub const ENERGY_SVG: &str = "energy.svg";
/// Optimizer convergence per stage and segment.
pub const CONVERGENCE_SVG: &str = "convergence.svg";
/// The serialised domain plan (input of the VDA 5050 export).
pub const PLAN_MODEL_JSON: &str = "plan-model.json";
/// Every plot a job may have, in the order the dashboard shows them.
pub const PLOTS: [&str; 3] = [TOP_VIEW_SVG, ENERGY_SVG, CONVERGENCE_SVG];
/// Media type of the plots.
pub const SVG_MEDIA_TYPE: &str = "image/svg+xml";
/// Media type of a `<plot>.error` record.
pub const ERROR_MEDIA_TYPE: &str = "text/plain; charset=utf-8";

/// Name of the artifact that records why `plot` could not be drawn.
pub fn failure_name(plot: &str) -> String {
    format!("{plot}.error")
}

/// What the artifacts of one job are drawn from.
#[derive(Clone, Copy)]
pub struct PlanFiles<'a> {
    pub job: &'a Job,
    /// The plan the job returns.
    pub plan: &'a Plan,
    /// For optimizer jobs: the benchmark plan of the same job, drawn for comparison.
    pub benchmark: Option<&'a Plan>,
    /// For optimizer jobs: the convergence histories.
    pub history: Option<&'a ConvergenceHistory>,
}

/// The artifacts of a finished plan: the plots (or their `.error` records) and the plan
/// model. `Err` only when the plan model cannot be serialised.
pub fn artifacts(files: &PlanFiles<'_>) -> Result<Vec<Artifact>, PlanFailure> {
    let mut out = vec![
        plot_artifact(TOP_VIEW_SVG, top_view(files.job, files.plan)),
        plot_artifact(ENERGY_SVG, energy(files)),
    ];
    if let Some(history) = files.history {
        out.push(plot_artifact(CONVERGENCE_SVG, convergence(history)));
    }
    out.push(plan_model(files.plan)?);
    Ok(out)
}

fn energy(files: &PlanFiles<'_>) -> Result<String, PlotError> {
    match (files.history, files.benchmark) {
        (Some(_), Some(benchmark)) => {
            energy_over_time(&[("benchmark", benchmark), ("optimized", files.plan)])
        }
        (Some(_), None) => energy_over_time(&[("optimized", files.plan)]),
        (None, _) => energy_over_time(&[("benchmark", files.plan)]),
    }
}

/// The artifact of a rendered plot: the SVG, or `<name>.error` with the reason.
pub fn plot_artifact(name: &str, rendered: Result<String, PlotError>) -> Artifact {
    match rendered {
        Ok(svg) => Artifact {
            name: name.to_string(),
            media_type: SVG_MEDIA_TYPE.to_string(),
            body: svg.into_bytes(),
        },
        Err(e) => {
            tracing::warn!(plot = name, error = %e, "a plot could not be drawn; the job keeps its plan");
            Artifact {
                name: failure_name(name),
                media_type: ERROR_MEDIA_TYPE.to_string(),
                body: e.to_string().into_bytes(),
            }
        }
    }
}

/// The plan model artifact: `plan` as JSON without its samples (the trajectory keeps them).
pub fn plan_model(plan: &Plan) -> Result<Artifact, PlanFailure> {
    let body = serde_json::to_vec(&plan.without_samples())
        .map_err(|e| PlanFailure::Internal(format!("serialising the plan model: {e}")))?;
    Ok(Artifact {
        name: PLAN_MODEL_JSON.to_string(),
        media_type: "application/json".to_string(),
        body,
    })
}

/// The plan stored as [`PLAN_MODEL_JSON`]: without samples, or with them as earlier builds
/// stored it.
pub fn read_plan_model(body: &[u8]) -> Result<Plan, String> {
    serde_json::from_slice(body).map_err(|e| format!("{PLAN_MODEL_JSON}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::PlannerKind;

    fn case1() -> (Job, Plan) {
        let text = include_str!("../../examples/thesis-case1.json");
        let job =
            crate::cli::plan::parse_job_with_overrides(text, Some(PlannerKind::Benchmark), None)
                .unwrap();
        let plan = crate::planning::plan_benchmark(&job).unwrap();
        (job, plan)
    }

    #[test]
    fn a_benchmark_job_keeps_a_top_view_an_energy_plot_and_its_plan_model_but_no_convergence() {
        let (job, plan) = case1();
        let files = PlanFiles {
            job: &job,
            plan: &plan,
            benchmark: None,
            history: None,
        };
        let out = artifacts(&files).unwrap();
        let names: Vec<&str> = out.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, [TOP_VIEW_SVG, ENERGY_SVG, PLAN_MODEL_JSON]);
        for a in &out[..2] {
            assert_eq!(a.media_type, SVG_MEDIA_TYPE);
            roxmltree::Document::parse(std::str::from_utf8(&a.body).unwrap()).unwrap();
        }
        let model = read_plan_model(&out[2].body).unwrap();
        assert!(model.samples.is_empty(), "the trajectory keeps the samples");
        assert_eq!(model, plan.without_samples());
        assert_eq!(
            Plan {
                samples: plan.samples.clone(),
                ..model
            },
            plan
        );
    }

    #[test]
    fn a_plot_that_cannot_be_drawn_is_replaced_by_a_record_of_why() {
        let failed = plot_artifact(
            ENERGY_SVG,
            Err(PlotError::Drawing {
                plot: "energy",
                message: "backend exploded".into(),
            }),
        );
        assert_eq!(failed.name, "energy.svg.error");
        assert_eq!(failed.media_type, ERROR_MEDIA_TYPE);
        let text = String::from_utf8(failed.body).unwrap();
        assert!(
            text.contains("energy") && text.contains("backend exploded"),
            "{text}"
        );
    }

    #[test]
    fn a_plan_model_that_is_not_a_plan_is_refused_with_its_name() {
        let e = read_plan_model(b"{\"planner\": 3}").unwrap_err();
        assert!(e.starts_with(PLAN_MODEL_JSON), "{e}");
    }
}
