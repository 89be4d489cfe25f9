//! What the optimizer records beside the plan: variables, termination reasons, initial and
//! optimized energies per segment, the benchmark's energy and the saving, and the
//! convergence histories per stage and segment.

use crate::job::InitialSolution;
use crate::optimize::{HistoryEntry, TerminationReason};
use crate::trajectory::SegmentKind;
use serde::{Deserialize, Serialize};

/// One stage's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageReport {
    pub termination: TerminationReason,
    pub iterations: u64,
    pub evaluations: u64,
    /// Values of the best candidate's variables.
    pub variables: Vec<f64>,
    /// Its cost (stage 1: centre plus wheel path length (4.17) [m]).
    pub cost: f64,
}

/// One segment's stage-2 run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentOptimization {
    pub segment: usize,
    pub task: usize,
    pub kind: SegmentKind,
    pub termination: TerminationReason,
    pub iterations: u64,
    pub evaluations: u64,
    /// p5 coefficients then the b3 fraction of the best candidate.
    pub variables: Vec<f64>,
    /// Energy of the first feasible solution of the run [J] (the thesis' "initial" of
    /// Table 5.6); `None` if none was feasible.
    pub initial_energy_j: Option<f64>,
    pub optimized_energy_j: f64,
    pub feasible: bool,
}

/// The optimizer's record in a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizationReport {
    pub initial: InitialSolution,
    pub stage1: StageReport,
    pub segments: Vec<SegmentOptimization>,
    /// Total energy of the benchmark plan of the same job [J].
    pub benchmark_energy_j: Option<f64>,
    /// `(benchmark − optimized) / benchmark`; `None` exactly when there is no feasible
    /// benchmark plan, and then [`Self::benchmark_unavailable`] says why.
    pub saving: Option<f64>,
    /// Why the job has no feasible benchmark plan to measure the saving against (the task
    /// the benchmark planner could not plan, or the checks its plan fails).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub benchmark_unavailable: Option<String>,
    /// Wall time of the optimization [s] (informational; not part of the deterministic plan).
    pub wall_time_s: f64,
    /// Wall time of stage 1 alone [s] (informational).
    pub stage1_wall_time_s: f64,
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
pub struct SegmentHistory {
    pub segment: usize,
    pub task: usize,
    pub kind: SegmentKind,
    pub entries: Vec<HistoryEntry>,
}

/// Convergence histories of both stages (empty by default).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ConvergenceHistory {
    pub stage1: Vec<HistoryEntry>,
    pub segments: Vec<SegmentHistory>,
}
