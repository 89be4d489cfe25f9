//! One entry point for every planner: [`plan`] runs the planner a job names and hands back
//! the plan with what the planner records beside it.

use super::control::{PlanControl, Progress};
use super::error::PlanError;
use super::optimized::{ConvergenceHistory, plan_optimized, plan_optimized_against};
use super::reach::maps::ReachMaps;
use super::relabel::{relabel_error, relabel_history, relabel_plan};
use super::result::PlanResult;
use crate::job::{Job, PlannerKind};

/// Plan `job` with the planner it names: the benchmark planner (5.1) or the two-stage
/// optimizer (Chapter 4), serving the tasks in the document's order or, with
/// `planner.order` optimize, in the order [`super::sequence::execution_order`] chooses.
/// Reports [`super::Stage::Planning`] first; a job cancelled before it starts, or while the
/// optimizer runs, ends in [`PlanError::Cancelled`].
/// The map slices the plan needs come from `control.reach` (maps of the plan's own without).
pub fn plan(job: &Job, control: PlanControl<'_>) -> Result<PlanResult, PlanError> {
    control.with_reach(|control, maps| plan_with(job, control, maps))
}

fn plan_with(
    job: &Job,
    control: PlanControl<'_>,
    maps: &ReachMaps,
) -> Result<PlanResult, PlanError> {
    control.report(&Progress::default());
    if control.is_cancelled() {
        return Err(PlanError::Cancelled);
    }
    let order = super::sequence::execution_order(job, maps);
    if order.iter().enumerate().all(|(k, &i)| k == i) {
        return plan_as_given(job, control, maps);
    }
    if control.is_cancelled() {
        return Err(PlanError::Cancelled);
    }
    let served = job.in_order(&order);
    let planned = match job.planner().kind() {
        PlannerKind::Benchmark => plan_as_given(&served, control, maps),
        PlannerKind::Optimized => plan_optimized_against(&served, Some(job), control),
    };
    let mut result = planned.map_err(|e| relabel_error(e, &order))?;
    relabel_plan(&mut result.plan, &order);
    relabel_history(&mut result.history, &order);
    Ok(result)
}

/// Plan `job`'s tasks in its own order with the planner it names.
fn plan_as_given(
    job: &Job,
    control: PlanControl<'_>,
    maps: &ReachMaps,
) -> Result<PlanResult, PlanError> {
    match job.planner().kind() {
        PlannerKind::Benchmark => Ok(PlanResult {
            plan: super::benchmark::plan_benchmark_retimed(job, maps)?,
            history: ConvergenceHistory::default(),
            benchmark: None,
        }),
        PlannerKind::Optimized => plan_optimized(job, control),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::{CancelReason, CancelToken};
    use crate::planning::plan_benchmark;
    use crate::planning::result::energy_saving;
    use crate::planning::{ProgressSink, ReachMaps, Stage};
    use std::sync::Mutex;

    fn case1() -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        Job::from_json_str(&text, &crate::job::JobLimits::default()).unwrap()
    }

    struct Recorder(Mutex<Vec<Progress>>);
    impl ProgressSink for Recorder {
        fn report(&self, progress: &Progress) {
            self.0.lock().unwrap().push(progress.clone());
        }
    }

    #[test]
    fn a_benchmark_job_is_planned_by_the_benchmark_planner_without_history() {
        let job = case1();
        assert_eq!(job.planner().kind(), PlannerKind::Benchmark);
        let sink = Recorder(Mutex::new(Vec::new()));
        let control = PlanControl {
            cancel: None,
            progress: Some(&sink),
            clock: None,
            reach: None,
        };
        let result = plan(&job, control).unwrap();
        assert_eq!(result.plan, plan_benchmark(&job).unwrap());
        assert_eq!(result.history, ConvergenceHistory::default());
        assert_eq!(result.benchmark, None);
        assert_eq!(result.benchmark_comparison(), None);
        let seen = sink.0.into_inner().unwrap();
        assert_eq!(seen.len(), 1);
        assert_eq!(seen[0].stage, Stage::Planning);
    }

    #[test]
    fn a_job_cancelled_before_it_starts_is_not_planned() {
        let token = CancelToken::new();
        token.cancel(CancelReason::Shutdown);
        let control = PlanControl {
            cancel: Some(&token),
            progress: None,
            clock: None,
            reach: None,
        };
        assert_eq!(plan(&case1(), control), Err(PlanError::Cancelled));
    }

    /// The plan of a job whose task only stops of the reachability map serve, without
    /// wall times.
    fn corner_plan(control: PlanControl<'_>) -> crate::planning::Plan {
        let job = crate::planning::test_jobs::corner_task_job();
        let mut plan = plan(&job, control).unwrap().plan;
        plan.optimization = plan.optimization.map(|o| o.without_times());
        plan
    }

    #[test]
    fn plans_given_the_same_maps_share_their_slices_and_equal_a_plan_with_maps_of_its_own() {
        let maps = ReachMaps::default();
        let shared = PlanControl {
            reach: Some(&maps),
            ..PlanControl::default()
        };
        let first = corner_plan(shared);
        let built = maps.slice_count();
        assert!(built > 0, "the corner task is served from the map");
        let second = corner_plan(shared);
        assert_eq!(maps.slice_count(), built, "the second plan built no slice");
        assert_eq!(first, second);
        assert_eq!(corner_plan(PlanControl::default()), first);
    }

    #[test]
    fn the_comparison_measures_the_saving_against_the_benchmark_plan() {
        let job = case1();
        let benchmark = plan_benchmark(&job).unwrap();
        let result = PlanResult {
            plan: benchmark.clone(),
            history: ConvergenceHistory::default(),
            benchmark: Some(benchmark),
        };
        let c = result.benchmark_comparison().unwrap();
        assert_eq!(c.benchmark_j, c.plan_j);
        assert_eq!(c.saving, 0.0);
        assert_eq!(energy_saving(200.0, 150.0), 0.25);
    }
}
