//! What the optimizer records beside the plan: variables, termination reasons, initial and
//! optimized energies per segment, the benchmark's energy and the saving, and the
//! convergence histories per stage and segment.

use crate::job::InitialSolution;
use crate::optimize::{ClockKind, HistoryEntry, TerminationReason};
use crate::trajectory::SegmentKind;
use serde::{Deserialize, Serialize};

/// One stage's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct StageReport {
    pub termination: TerminationReason,
    /// Iterations run (the initial evaluation, iteration 0, does not count).
    pub iterations: u64,
    /// Cost-function evaluations.
    pub evaluations: u64,
    /// Values of the best candidate's variables.
    pub variables: Vec<f64>,
    /// Its cost: centre plus wheel path length (4.17) [m], or the estimated energy [J] with
    /// `planner.stage1_cost = energy`.
    pub cost: f64,
}

/// One segment's stage-2 run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct SegmentOptimization {
    /// Index of the segment (0-based) in the plan's `segments`.
    pub segment: usize,
    /// Index of the task (0-based) the segment serves.
    pub task: usize,
    pub kind: SegmentKind,
    pub termination: TerminationReason,
    /// Iterations run (the initial evaluation, iteration 0, does not count).
    pub iterations: u64,
    /// Cost-function evaluations.
    pub evaluations: u64,
    /// p5 coefficients then the b3 fraction of the best candidate.
    pub variables: Vec<f64>,
    /// Energy of the first feasible solution of the run [J] (the thesis' "initial" of
    /// Table 5.6); `null` if none was feasible.
    #[cfg_attr(feature = "service", schema(required = true))]
    pub initial_energy_j: Option<f64>,
    /// Energy of the best solution of the run [J].
    pub optimized_energy_j: f64,
    /// Whether the best solution of the run is feasible.
    pub feasible: bool,
    /// The segment whose optimum this segment is, played backwards (an `arm_to_rest` that
    /// retraces its task's `arm_to_task`: same energy, limits, clearance and tipping margin by
    /// time-reversal symmetry, checked on its own); no search of its own ran, and `termination`,
    /// `initial_energy_j` and the history are that segment's. Absent for a segment searched
    /// on its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reversal_of: Option<usize>,
}

/// The optimizer's record in a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct OptimizationReport {
    pub initial: InitialSolution,
    /// Stage 1: the platform stops and paths.
    pub stage1: StageReport,
    /// Stage 2, per segment in the order of the plan's `segments`.
    pub segments: Vec<SegmentOptimization>,
    /// Total energy of the benchmark plan of the same job [J], serving the document's order
    /// (so that, with `planner.order` optimize, `saving` includes what the order bought);
    /// `null` without a feasible benchmark plan.
    #[cfg_attr(feature = "service", schema(required = true))]
    pub benchmark_energy_j: Option<f64>,
    /// `(benchmark − optimized) / benchmark`; `null` exactly when there is no feasible
    /// benchmark plan, and then `benchmark_unavailable` says why.
    #[cfg_attr(feature = "service", schema(required = true))]
    pub saving: Option<f64>,
    /// Why the job has no feasible benchmark plan to measure the saving against (the task
    /// the benchmark planner could not plan, or the checks its plan fails).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub benchmark_unavailable: Option<String>,
    /// Why the plan is not the optimizer's own as the job asks: the optimizer's plan failed
    /// the plan's checks (named here) and the benchmark's waypoints, retimed as the job asks,
    /// passed them; or the plan with durations allocated within the rule's cycle failed them
    /// and the optimizer's plan with the rule's durations passed. Absent when the plan is the
    /// optimizer's as asked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub fallback: Option<String>,
    /// Set when the time budget cut the optimization short (`null`/absent otherwise): the
    /// plan is then the best found within the budget, or the benchmark's (`fallback` says
    /// so) where that is better, and may differ from the plan of a run with more time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Truncation))]
    pub truncated: Option<Truncation>,
    /// Total energy of the benchmark plan serving the plan's own order [J], when that is not
    /// the document's (`planner.order` optimize); absent otherwise, and without a feasible
    /// benchmark plan in that order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub benchmark_in_order_energy_j: Option<f64>,
    /// `(benchmark in order − optimized) / benchmark in order`: the saving of the stops and
    /// the motion alone, at the plan's own order; absent with `benchmark_in_order_energy_j`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub saving_in_order: Option<f64>,
    /// Wall time of the optimization [s] (informational; not part of the deterministic plan).
    pub wall_time_s: f64,
    /// Wall time of stage 1 alone [s] (informational).
    pub stage1_wall_time_s: f64,
}

/// Why a plan was cut short.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub enum TruncationReason {
    /// `planner.time_budget_s` ran out before the iteration caps or the convergence rules
    /// ended every search.
    TimeBudget,
}

/// How an optimization was cut short: the first search the budget ended and how many it
/// ended or left out in all.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Truncation {
    pub reason: TruncationReason,
    /// The stage of the first search cut: 1 (platform stops and paths, on half the budget)
    /// or 2 (the segments, on the rest).
    pub stage: u8,
    /// The budget, `planner.time_budget_s` [s].
    pub budget_s: f64,
    /// What the budget is measured on: `cpu` (the CPU time of the job's own planning
    /// threads) or `wall`.
    pub clock: ClockKind,
    /// What that clock read when the first search was cut [s].
    pub used_s: f64,
    /// Searches the budget ended early or left out (stage 1, stage-2 segments and their
    /// restarts).
    pub searches: u32,
}

impl Truncation {
    /// One line for logs and failure reasons.
    pub fn describe(&self) -> String {
        let clock = match self.clock {
            ClockKind::Cpu => "CPU",
            ClockKind::Wall => "wall-clock",
        };
        format!(
            "planner.time_budget_s = {} s of {clock} time ran out in stage {} after {:.3} s; \
             {} search(es) cut short",
            self.budget_s, self.stage, self.used_s, self.searches
        )
    }
}

impl OptimizationReport {
    /// Zero the wall times: what must be bit-identical between two runs of the same job.
    pub fn without_times(mut self) -> Self {
        self.wall_time_s = 0.0;
        self.stage1_wall_time_s = 0.0;
        self
    }

    /// Stage-2 evaluations, all segments.
    pub fn stage2_evaluations(&self) -> u64 {
        self.segments.iter().map(|s| s.evaluations).sum()
    }
}

/// Convergence history of one segment in stage 2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct SegmentHistory {
    /// Index of the segment (0-based) in the plan's `segments`.
    pub segment: usize,
    /// Index of the task (0-based) the segment serves.
    pub task: usize,
    pub kind: SegmentKind,
    /// One entry per iteration, from iteration 0 (the initial solution); costs are energies
    /// [J].
    pub entries: Vec<HistoryEntry>,
}

/// Convergence histories of both stages (both empty for the benchmark planner).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = History))]
pub struct ConvergenceHistory {
    /// Stage 1, one entry per iteration from iteration 0 (the initial solution); costs are
    /// centre plus wheel path lengths (4.17) [m], or estimated energies [J] with
    /// `planner.stage1_cost = energy`.
    pub stage1: Vec<HistoryEntry>,
    /// Stage 2, per segment.
    pub segments: Vec<SegmentHistory>,
}
