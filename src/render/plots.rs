//! The plots of a finished plan (`GET /v1/jobs/{id}/plots/{name}`):
//!
//! - [`TOP_VIEW_SVG`]: the workspace from above with the footprint at every stop (Figure 5.4);
//! - [`ENERGY_SVG`]: cumulative energy over time, arm vs platform; an optimizer plan is drawn
//!   next to the benchmark plan it is compared with (Figures 5.5–5.6), a benchmark plan alone;
//! - [`MOTION_SVG`]: joint rates, platform speed and acceleration over time with the limits
//!   the job's robot document states (`robot.limits`), every plan;
//! - [`CONVERGENCE_SVG`]: optimizer plans only (Figures 5.3, 5.9) — the benchmark planner
//!   runs no optimization;
//! - [`PARETO_SVG`]: the energy–cycle-time curve, for jobs that ask for it
//!   (`planner.pareto_points`).
//!
//! A plot that cannot be drawn is an error of that plot alone: the plan and trajectory, which
//! the robot needs, are served regardless.

use super::record::PlanRecord;
use crate::job::PlannerKind;
use crate::plots::{PlotError, convergence, energy_over_time, motion, pareto, top_view};

/// Top view of the workspace, stops and paths.
pub const TOP_VIEW_SVG: &str = "top-view.svg";
/// Cumulative energy over time.
pub const ENERGY_SVG: &str = "energy.svg";
/// Joint rates, platform speed and acceleration against the robot's stated limits.
pub const MOTION_SVG: &str = "motion.svg";
/// Optimizer convergence per stage and segment.
pub const CONVERGENCE_SVG: &str = "convergence.svg";
/// Energy against cycle time (jobs with `planner.pareto_points`).
pub const PARETO_SVG: &str = "pareto.svg";
/// Every plot a job may have, in the order the dashboard shows them.
pub const PLOTS: [&str; 5] = [
    TOP_VIEW_SVG,
    ENERGY_SVG,
    MOTION_SVG,
    CONVERGENCE_SVG,
    PARETO_SVG,
];
/// Media type of the plots.
pub const SVG_MEDIA_TYPE: &str = "image/svg+xml";

/// Whether the plan of `record` has the plot `name` (one of [`PLOTS`]).
pub fn has_plot(record: &PlanRecord, name: &str) -> bool {
    match name {
        TOP_VIEW_SVG | ENERGY_SVG | MOTION_SVG => true,
        CONVERGENCE_SVG => record.result.plan.planner == PlannerKind::Optimized,
        PARETO_SVG => record.result.plan.pareto.is_some(),
        _ => false,
    }
}

/// The SVG of plot `name`, or `None` when the plan has no such plot.
pub fn plot(record: &PlanRecord, name: &str) -> Option<Result<String, PlotError>> {
    if !has_plot(record, name) {
        return None;
    }
    let result = &record.result;
    Some(match name {
        TOP_VIEW_SVG => top_view(&record.job, &result.plan),
        ENERGY_SVG => match (result.plan.planner, &result.benchmark) {
            (PlannerKind::Optimized, Some(benchmark)) => {
                energy_over_time(&[("benchmark", benchmark), ("optimized", &result.plan)])
            }
            (PlannerKind::Optimized, None) => energy_over_time(&[("optimized", &result.plan)]),
            (PlannerKind::Benchmark, _) => energy_over_time(&[("benchmark", &result.plan)]),
        },
        MOTION_SVG => motion(&result.plan, &record.job.robot().limits),
        PARETO_SVG => match &result.plan.pareto {
            Some(curve) => pareto(curve),
            None => return None,
        },
        _ => convergence(&result.history),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::{Job, JobLimits};
    use crate::planning::PlanControl;

    fn case1(kind: PlannerKind, max_iterations: u32) -> PlanRecord {
        case1_with_curve(kind, max_iterations, 0)
    }

    fn case1_with_curve(kind: PlannerKind, max_iterations: u32, pareto_points: u32) -> PlanRecord {
        let text = include_str!("../../examples/thesis-case1.json");
        let mut document = Job::from_json_str(text, &JobLimits::default())
            .unwrap()
            .document();
        document.planner.kind = kind;
        document.planner.max_iterations = max_iterations;
        document.planner.pareto_points = pareto_points;
        if pareto_points > 0 {
            // The curve's fast end is the fastest plan, physical only under stated limits.
            document.robot = Some(crate::robot::RobotSpec {
                limits: crate::robot::realistic_limits(),
                ..crate::robot::RobotSpec::vincitech()
            });
        }
        let job = Job::from_document(document, &JobLimits::default()).unwrap();
        let result = crate::planning::plan(&job, PlanControl::default()).unwrap();
        PlanRecord { job, result }
    }

    fn is_svg(svg: &str) {
        roxmltree::Document::parse(svg).unwrap();
    }

    #[test]
    fn a_benchmark_plan_has_a_top_view_an_energy_and_a_motion_plot_but_no_convergence() {
        let record = case1(PlannerKind::Benchmark, 400);
        for name in [TOP_VIEW_SVG, ENERGY_SVG, MOTION_SVG] {
            is_svg(&plot(&record, name).unwrap().unwrap());
        }
        assert!(plot(&record, CONVERGENCE_SVG).is_none());
        assert!(plot(&record, PARETO_SVG).is_none());
        assert!(plot(&record, "other.svg").is_none());
    }

    #[test]
    fn an_optimizer_plan_has_all_four_plots_and_draws_its_benchmark_beside_it() {
        let record = case1(PlannerKind::Optimized, 5);
        assert!(record.result.benchmark.is_some());
        for name in [TOP_VIEW_SVG, ENERGY_SVG, MOTION_SVG, CONVERGENCE_SVG] {
            is_svg(&plot(&record, name).unwrap().unwrap());
        }
        assert!(plot(&record, PARETO_SVG).is_none());
        let energy = plot(&record, ENERGY_SVG).unwrap().unwrap();
        assert!(energy.contains("benchmark") && energy.contains("optimized"));
    }

    #[test]
    fn a_plan_with_its_curve_has_the_pareto_plot_with_the_benchmarks_point() {
        let record = case1_with_curve(PlannerKind::Optimized, 5, 4);
        assert!(PLOTS.iter().all(|name| has_plot(&record, name)));
        let svg = plot(&record, PARETO_SVG).unwrap().unwrap();
        is_svg(&svg);
        assert!(
            svg.contains("cycle time") && svg.contains("benchmark"),
            "{svg}"
        );
    }

    #[test]
    fn plots_are_deterministic() {
        let record = case1(PlannerKind::Benchmark, 400);
        assert_eq!(
            plot(&record, TOP_VIEW_SVG).unwrap(),
            plot(&record, TOP_VIEW_SVG).unwrap()
        );
    }
}
