//! What a caller sees of a running plan and how it stops it: progress reports and the
//! cancellation token. [`Progress`] serialises as the job status of the service
//! (`GET /v1/jobs/{id}` and its event stream).

use super::reach::maps::ReachMaps;
use crate::optimize::{CancelToken, HistoryEntry, WorkClock};
use serde::{Deserialize, Serialize};

/// The step a job is in: `planning` (started; the benchmark planner reports nothing else),
/// `stop_optimization` (stage 1 of the optimizer: platform stops and paths) or
/// `segment_optimization` (stage 2: per-segment paths and time laws).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Planning has started (the benchmark planner reports nothing else).
    #[default]
    Planning,
    /// Stage 1 of the optimizer: platform stops and paths (4.3).
    StopOptimization,
    /// Stage 2 of the optimizer: per-segment paths and time laws (4.4).
    SegmentOptimization,
}

/// Where a running job is.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Progress {
    pub stage: Stage,
    /// Segment k (1-based) of `segments`; stage 2 only.
    #[cfg_attr(feature = "service", schema(minimum = 1))]
    pub segment: Option<u32>,
    /// Segments of stage 2.
    #[cfg_attr(feature = "service", schema(minimum = 1))]
    pub segments: Option<u32>,
    /// Optimizer iteration of the current run.
    pub iteration: u64,
    /// Best cost so far (stage 1: path cost [m], the cost of (4.17); stage 2: energy [J]);
    /// `null` while the best is penalized or not finite.
    pub best_cost: Option<f64>,
    /// Cost-function evaluations so far in the current run (stage 1, or this segment's run
    /// in stage 2).
    pub evaluations: u64,
}

impl Progress {
    /// The report of one optimizer iteration of stage 1.
    pub(crate) fn stop_optimization(entry: &HistoryEntry) -> Self {
        Self::of_iteration(Stage::StopOptimization, entry)
    }

    /// The report of one optimizer iteration of segment `index` (0-based) of `count` in
    /// stage 2.
    pub(crate) fn segment_optimization(entry: &HistoryEntry, index: usize, count: usize) -> Self {
        Progress {
            segment: Some(one_based(index)),
            segments: Some(saturating_u32(count)),
            ..Self::of_iteration(Stage::SegmentOptimization, entry)
        }
    }

    fn of_iteration(stage: Stage, entry: &HistoryEntry) -> Self {
        Progress {
            stage,
            segment: None,
            segments: None,
            iteration: entry.iteration,
            best_cost: (!entry.penalized && entry.best_cost.is_finite()).then_some(entry.best_cost),
            evaluations: entry.evaluations,
        }
    }
}

fn saturating_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn one_based(index: usize) -> u32 {
    saturating_u32(index).saturating_add(1)
}

/// Receives progress reports (from several threads at once in stage 2).
pub trait ProgressSink: Send + Sync {
    fn report(&self, progress: &Progress);
}

/// Cancellation, progress, the clock of the time budget and the reachability maps for a
/// run; the default neither cancels nor reports, measures the budget in wall time from the
/// start of the plan and builds the map slices it needs into maps of the plan's own.
#[derive(Default, Clone, Copy)]
pub struct PlanControl<'a> {
    pub cancel: Option<&'a CancelToken>,
    pub progress: Option<&'a dyn ProgressSink>,
    /// The clock `planner.time_budget_s` is measured on: the CPU time of the job's own pool
    /// ([`super::JobPool`]), as `mmplan plan` and the service measure it. `None`: wall time
    /// from the start of the plan.
    pub clock: Option<&'a dyn WorkClock>,
    /// The maps whose slices the plan uses and adds to, shared with the other plans of the
    /// caller. `None`: maps of the plan's own, dropped when it ends.
    pub reach: Option<&'a ReachMaps>,
}

impl PlanControl<'_> {
    pub(crate) fn report(&self, progress: &Progress) {
        if let Some(sink) = self.progress {
            sink.report(progress);
        }
    }

    pub(crate) fn is_cancelled(&self) -> bool {
        self.cancel.is_some_and(CancelToken::is_cancelled)
    }

    /// Run `work` with this control and its reachability maps: the control's own, or maps
    /// made for this run when it names none.
    pub(crate) fn with_reach<R>(self, work: impl FnOnce(PlanControl<'_>, &ReachMaps) -> R) -> R {
        match self.reach {
            Some(maps) => work(self, maps),
            None => {
                let own = ReachMaps::default();
                work(
                    PlanControl {
                        reach: Some(&own),
                        ..self
                    },
                    &own,
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(penalized: bool, best_cost: f64) -> HistoryEntry {
        HistoryEntry {
            iteration: 7,
            best_cost,
            best_penalty: if penalized { 1.0 } else { 0.0 },
            penalized,
            evaluations: 99,
            unchanged_iterations: 0,
            elapsed_s: 0.5,
        }
    }

    #[test]
    fn progress_serialises_as_the_job_status() {
        let p = Progress::segment_optimization(&entry(false, 12.5), 0, 3);
        assert_eq!(
            serde_json::to_value(&p).unwrap(),
            serde_json::json!({"stage": "segment_optimization", "segment": 1, "segments": 3,
                               "iteration": 7, "best_cost": 12.5, "evaluations": 99})
        );
        let s1 = Progress::stop_optimization(&entry(true, 3.0));
        assert_eq!(
            serde_json::to_value(&s1).unwrap(),
            serde_json::json!({"stage": "stop_optimization", "segment": null, "segments": null,
                               "iteration": 7, "best_cost": null, "evaluations": 99})
        );
        assert_eq!(
            serde_json::to_value(Progress::default()).unwrap()["stage"],
            "planning"
        );
        let back: Progress = serde_json::from_value(serde_json::to_value(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn a_non_finite_best_cost_is_not_reported() {
        let p = Progress::stop_optimization(&entry(false, f64::INFINITY));
        assert_eq!(p.best_cost, None);
    }
}
