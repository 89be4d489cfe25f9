//! What the feasibility pass reports: the worst violation of each check.

use super::kind::Check;
use crate::trajectory::SegmentKind;
use serde::{Deserialize, Serialize};

/// The worst violation of one check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Violation {
    pub check: Check,
    /// How far it is violated, in the check's unit.
    pub amount: f64,
    /// The check's unit: m, rad, N, m/s, m/s², rad/s, rad/s², N·m, or empty for σ_min.
    pub unit: String,
    /// Index of the task (0-based) in the job document.
    pub task: usize,
    /// Index of the segment (0-based) in the plan's `segments`.
    pub segment: usize,
    pub kind: SegmentKind,
    /// Index of the sample (0-based) in the trajectory.
    pub sample: usize,
    /// Time of that sample from the start of the plan [s].
    pub t_s: f64,
    /// What was hit or which joint, when known.
    pub detail: String,
    /// Number of samples violating this check.
    pub samples_violating: usize,
}

/// Result of the feasibility pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct FeasibilityReport {
    /// Whether no check failed at any state.
    pub feasible: bool,
    /// States checked: the stored samples and the starting side of every segment boundary.
    pub samples_checked: usize,
    /// Worst violation per failing check.
    pub violations: Vec<Violation>,
    /// Margin kept against the singularity: the smallest σ_min(J) on the task lines [-]
    /// (0 without task lines).
    pub min_sigma_on_task_lines: f64,
    /// Margin kept against tipping: the smallest normal force of a wheel edge [N] (0 without
    /// samples).
    pub min_edge_force_n: f64,
    /// The largest deviation of the tool from its straight task line [m].
    pub max_task_line_deviation_m: f64,
    /// Certified lower bound of the robot–world distance over the whole plan, between the
    /// samples too [m] (at most 0.5 m); absent in plans stored before
    /// the certificate existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub min_clearance_m: Option<f64>,
    /// The clearance the plan was required to keep (`planner.clearance_m`, or less where the
    /// robot starts closer to the world) [m].
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(required = true))]
    pub required_clearance_m: f64,
}

impl FeasibilityReport {
    /// One line naming each failing check, where and by how much; tasks and segments by their
    /// 0-based index in the job document and the plan (`tasks[i]`, `segments[k]`).
    pub fn describe(&self) -> String {
        if self.feasible {
            return "feasible".into();
        }
        self.violations
            .iter()
            .map(|v| {
                format!(
                    "{} violated by {:.4} {} at t = {:.2} s (tasks[{}], segments[{}] {}{}{})",
                    v.check.name(),
                    v.amount,
                    v.unit,
                    v.t_s,
                    v.task,
                    v.segment,
                    v.kind,
                    if v.detail.is_empty() { "" } else { ", " },
                    v.detail
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }
}
