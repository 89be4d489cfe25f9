//! Why a job failed, in a form a plant engineer (and a client program) can act on: the kind
//! of failure, the task, the check that blocks it and by how much. [`JobFailure`] is the one
//! failure type of the product: the planner makes it, the service's worker adds its own kinds
//! (abandoned, internal), the store keeps it and the API serves it.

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

/// What kind of failure (`type` of a failed job's `failure`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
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
    /// The time budget ran out (`amount`: the budget [s]).
    TimeBudgetExceeded,
    /// Attempts to plan the job did not finish (the service stopped or lost them).
    Abandoned,
    /// An error inside the service.
    InternalError,
    /// The takt time (`planner.cycle_time_s`) is shorter than the fastest feasible plan
    /// (`amount`: that plan's cycle time [s]).
    CycleTimeTooShort,
    /// No collision-free platform route leads from the last task to the job's `end` pose.
    EndUnreachable,
}

impl FailureKind {
    /// The kind as it is written in `type` (`no-feasible-stop`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            FailureKind::NoFeasibleStop => "no-feasible-stop",
            FailureKind::TaskUnplannable => "task-unplannable",
            FailureKind::SegmentUnplannable => "segment-unplannable",
            FailureKind::InfeasiblePlan => "infeasible-plan",
            FailureKind::TimeBudgetExceeded => "time-budget-exceeded",
            FailureKind::Abandoned => "abandoned",
            FailureKind::InternalError => "internal-error",
            FailureKind::CycleTimeTooShort => "cycle-time-too-short",
            FailureKind::EndUnreachable => "end-unreachable",
        }
    }
}

/// Why a job failed: the kind, one line of explanation and, where they are known, the task,
/// the check that blocks it and by how much.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct JobFailure {
    /// What kind of failure: no platform stop serves a task; another reason a task or a
    /// segment cannot be planned; a plan that fails the feasibility pass; the time budget;
    /// attempts that did not finish; an error inside the service; a takt time
    /// (`planner.cycle_time_s`) shorter than the fastest plan, whose cycle time [s] is
    /// `amount`; no collision-free route to the job's `end` pose.
    #[serde(rename = "type")]
    pub kind: FailureKind,
    /// The whole explanation in one line.
    pub detail: String,
    /// 0-based `tasks[i]` of the job document.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(minimum = 0))]
    pub task: Option<usize>,
    /// The blocking check: reach, joint_limits, singularity, clearance, path,
    /// energy_estimate for stops; a feasibility check (joint_limits, singularity, tipping,
    /// platform_collision, arm_collision, clearance, task_line, platform_speed,
    /// platform_acceleration, platform_yaw_rate, platform_yaw_acceleration, joint_velocity,
    /// joint_torque) for plans; cycle_time for a takt that is too short.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<String>,
    /// How far the check is missed, in `unit`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amount: Option<f64>,
    /// m, rad, N, m/s, m/s², rad/s, rad/s², N·m, s, or empty for σ_min.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

impl JobFailure {
    /// A failure of `kind` explained by `detail` alone.
    pub fn new(kind: FailureKind, detail: impl Into<String>) -> Self {
        JobFailure {
            kind,
            detail: detail.into(),
            task: None,
            check: None,
            amount: None,
            unit: None,
        }
    }

    /// The time budget of `budget_s` seconds ran out.
    pub fn time_budget(detail: impl Into<String>, budget_s: f64) -> Self {
        JobFailure {
            amount: budget_s.is_finite().then_some(budget_s),
            unit: Some("s".into()),
            ..Self::new(FailureKind::TimeBudgetExceeded, detail)
        }
    }

    /// An error inside the service.
    pub fn internal(detail: impl Into<String>) -> Self {
        Self::new(FailureKind::InternalError, detail)
    }

    /// The one-line reason of the failed job (`failure_reason`): the detail, after
    /// `infeasible: ` where the planner found no feasible plan.
    pub fn summary(&self) -> String {
        match self.kind {
            FailureKind::TimeBudgetExceeded
            | FailureKind::Abandoned
            | FailureKind::InternalError => self.detail.clone(),
            _ => format!("infeasible: {}", self.detail),
        }
    }

    /// The planning attempts of a job did not finish.
    pub fn abandoned(attempts: u32) -> Self {
        Self::new(
            FailureKind::Abandoned,
            format!("abandoned after {attempts} attempts that did not finish"),
        )
    }
}

fn check_name<T: Serialize>(check: &T) -> Option<String> {
    serde_json::to_value(check)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
}

impl PlanError {
    /// The structured form of the error; `None` for a cancellation.
    pub fn failure(&self) -> Option<JobFailure> {
        let detail = self.to_string();
        Some(match self {
            PlanError::Blocked {
                task,
                check,
                amount,
                ..
            } => JobFailure {
                kind: FailureKind::NoFeasibleStop,
                detail,
                task: Some(*task),
                check: check_name(check),
                amount: amount.is_finite().then_some(*amount),
                unit: Some(check.unit().into()),
            },
            PlanError::Task { task, .. } => JobFailure {
                kind: FailureKind::TaskUnplannable,
                detail,
                task: Some(*task),
                check: None,
                amount: None,
                unit: None,
            },
            PlanError::Segment { task, .. } => JobFailure {
                kind: FailureKind::SegmentUnplannable,
                detail,
                task: Some(*task),
                check: None,
                amount: None,
                unit: None,
            },
            PlanError::CycleTime { fastest_s, .. } => JobFailure {
                kind: FailureKind::CycleTimeTooShort,
                detail,
                task: None,
                check: Some("cycle_time".into()),
                amount: Some(*fastest_s),
                unit: Some("s".into()),
            },
            PlanError::TimeBudget(t) => JobFailure {
                kind: FailureKind::TimeBudgetExceeded,
                detail,
                task: None,
                check: None,
                amount: Some(t.budget_s),
                unit: Some("s".into()),
            },
            PlanError::End { .. } => JobFailure {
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
    pub fn failure(&self) -> Option<JobFailure> {
        let v = self.violations.first()?;
        Some(JobFailure {
            kind: FailureKind::InfeasiblePlan,
            detail: self.describe(),
            task: Some(v.task),
            check: check_name(&v.check),
            amount: Some(v.amount),
            unit: Some(v.unit.clone()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const KINDS: [FailureKind; 9] = [
        FailureKind::NoFeasibleStop,
        FailureKind::TaskUnplannable,
        FailureKind::SegmentUnplannable,
        FailureKind::InfeasiblePlan,
        FailureKind::TimeBudgetExceeded,
        FailureKind::Abandoned,
        FailureKind::InternalError,
        FailureKind::CycleTimeTooShort,
        FailureKind::EndUnreachable,
    ];

    #[test]
    fn every_kind_is_written_as_its_serialised_name() {
        for kind in KINDS {
            assert_eq!(serde_json::to_value(kind).unwrap(), kind.as_str());
            let back: FailureKind = serde_json::from_value(kind.as_str().into()).unwrap();
            assert_eq!(back, kind);
        }
    }

    #[test]
    fn a_failure_without_details_serialises_as_type_and_detail_only() {
        let f = JobFailure::abandoned(2);
        assert_eq!(
            serde_json::to_value(&f).unwrap(),
            serde_json::json!({
                "type": "abandoned",
                "detail": "abandoned after 2 attempts that did not finish"
            })
        );
        let t = JobFailure::time_budget("time budget of 60 s exceeded", 60.0);
        let back: JobFailure = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.amount, Some(60.0));
    }
}
