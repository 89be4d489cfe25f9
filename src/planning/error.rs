//! Why a planner could not produce a plan, and the check that keeps a task from being
//! planned.

use crate::trajectory::SegmentKind;
use serde::{Deserialize, Serialize};

/// Why a planner could not produce a plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A task (0-based `tasks[i]` of the job document) cannot be planned.
    #[error("tasks[{task}]: {reason}")]
    Task { task: usize, reason: String },
    /// No platform stop serves a task: the check that blocks it and how far it is missed
    /// (in the check's unit).
    #[error("tasks[{task}]: {reason}")]
    Blocked {
        task: usize,
        check: BlockingCheck,
        amount: f64,
        reason: String,
    },
    /// A segment (0-based `segments[k]` of the plan) cannot be followed.
    #[error("segments[{segment}] ({kind:?} of tasks[{task}]): {reason}")]
    Segment {
        segment: usize,
        task: usize,
        kind: SegmentKind,
        reason: String,
    },
    /// `planner.cycle_time_s` is shorter than the fastest plan the robot's limits allow on
    /// the chosen paths.
    #[error(
        "planner.cycle_time_s = {cycle_time_s:.3} s is shorter than the fastest feasible plan \
         on the chosen paths, {fastest_s:.3} s"
    )]
    CycleTime { cycle_time_s: f64, fastest_s: f64 },
    /// The time budget cut the optimization short and the job asks to fail then
    /// (`planner.on_time_budget = fail`), or no plan was found within it.
    #[error("time budget exceeded: {}", .0.describe())]
    TimeBudget(crate::planning::optimized::Truncation),
    /// The platform cannot reach the job's `end` pose from where its last task leaves it.
    #[error("end: {reason}")]
    End { reason: String },
    #[error("plan cancelled")]
    Cancelled,
}

/// The check that keeps a task from being planned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BlockingCheck {
    /// The task is out of the arm's reach [m beyond it].
    Reach,
    /// Joint limits along the task line [rad].
    JointLimits,
    /// Singularity margin along the task line [σ_min short of the margin].
    Singularity,
    /// Clearance from walls, obstacles, the floor or the platform [m short of it].
    Clearance,
    /// The platform path into the stop [m short of the clearance].
    Path,
    /// An energy estimate that could not be computed.
    EnergyEstimate,
}

impl BlockingCheck {
    pub fn unit(&self) -> &'static str {
        match self {
            BlockingCheck::Reach | BlockingCheck::Clearance | BlockingCheck::Path => "m",
            BlockingCheck::JointLimits => "rad",
            BlockingCheck::Singularity | BlockingCheck::EnergyEstimate => "",
        }
    }
}
