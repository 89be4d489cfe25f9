//! Why a job got no feasible plan, in a form a plant engineer (and a client program) can act
//! on: the kind of failure, the task, the check that blocks it and by how much.

use super::check::report::FeasibilityReport;
use super::error::{BlockingCheck, PlanError};
use super::reach::stops::TaskConfigurationError;
use serde::{Deserialize, Serialize};

impl TaskConfigurationError {
    /// The check and how far the best candidate misses it.
    pub fn blocking(&self) -> (BlockingCheck, f64) {
        match self {
            TaskConfigurationError::Unreachable { residual_m } => {
                (BlockingCheck::Reach, *residual_m)
            }
            TaskConfigurationError::JointLimits { excess_rad } => {
                (BlockingCheck::JointLimits, *excess_rad)
            }
            TaskConfigurationError::Singular { sigma_min } => {
                (BlockingCheck::Singularity, -*sigma_min)
            }
            TaskConfigurationError::Collision { shortfall_m, .. } => {
                (BlockingCheck::Clearance, *shortfall_m)
            }
        }
    }
}

/// What kind of failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureKind {
    /// No platform stop serves a task.
    NoFeasibleStop,
    /// A task cannot be planned for another reason.
    TaskUnplannable,
    /// A segment of the plan cannot be followed.
    SegmentUnplannable,
    /// A plan was made but fails the feasibility pass.
    InfeasiblePlan,
    /// The takt time is shorter than the fastest feasible plan (`amount`: that plan's
    /// cycle time).
    CycleTimeTooShort,
    /// The time budget ran out (`amount`: the budget).
    TimeBudgetExceeded,
    /// No collision-free platform route leads from the last task to the job's `end` pose.
    EndUnreachable,
}

/// A failure with the task, the check and the amount where they are known.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFailureReport {
    #[serde(rename = "type")]
    pub kind: FailureKind,
    /// The whole explanation in one line.
    pub detail: String,
    /// 0-based `tasks[i]` of the job document.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub task: Option<usize>,
    /// The blocking check (`reach`, `joint_limits`, `singularity`, `clearance`, `path`,
    /// `energy_estimate` for stops; a feasibility check's name for plans).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<String>,
    /// How far it is missed, in `unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amount: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

fn check_name<T: Serialize>(check: &T) -> Option<String> {
    serde_json::to_value(check)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
}

impl PlanError {
    /// The structured form of the error; `None` for a cancellation.
    pub fn failure(&self) -> Option<PlanFailureReport> {
        let detail = self.to_string();
        Some(match self {
            PlanError::Blocked {
                task,
                check,
                amount,
                ..
            } => PlanFailureReport {
                kind: FailureKind::NoFeasibleStop,
                detail,
                task: Some(*task),
                check: check_name(check),
                amount: amount.is_finite().then_some(*amount),
                unit: Some(check.unit().into()),
            },
            PlanError::Task { task, .. } => PlanFailureReport {
                kind: FailureKind::TaskUnplannable,
                detail,
                task: Some(*task),
                check: None,
                amount: None,
                unit: None,
            },
            PlanError::Segment { task, .. } => PlanFailureReport {
                kind: FailureKind::SegmentUnplannable,
                detail,
                task: Some(*task),
                check: None,
                amount: None,
                unit: None,
            },
            PlanError::CycleTime { fastest_s, .. } => PlanFailureReport {
                kind: FailureKind::CycleTimeTooShort,
                detail,
                task: None,
                check: Some("cycle_time".into()),
                amount: Some(*fastest_s),
                unit: Some("s".into()),
            },
            PlanError::TimeBudget(t) => PlanFailureReport {
                kind: FailureKind::TimeBudgetExceeded,
                detail,
                task: None,
                check: None,
                amount: Some(t.budget_s),
                unit: Some("s".into()),
            },
            PlanError::End { .. } => PlanFailureReport {
                kind: FailureKind::EndUnreachable,
                detail,
                task: None,
                check: Some("path".into()),
                amount: None,
                unit: None,
            },
            PlanError::Cancelled => return None,
        })
    }
}

impl FeasibilityReport {
    /// The structured form of an infeasible plan's report: the first failing check (in the
    /// order of [`super::Check`]) with its task and amount; `None` for a feasible plan.
    pub fn failure(&self) -> Option<PlanFailureReport> {
        let v = self.violations.first()?;
        Some(PlanFailureReport {
            kind: FailureKind::InfeasiblePlan,
            detail: self.describe(),
            task: Some(v.task),
            check: check_name(&v.check),
            amount: Some(v.amount),
            unit: Some(v.unit.clone()),
        })
    }
}
