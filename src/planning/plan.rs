//! The plan a planner returns: stops, segments, energies, the continuous motion, the sampled
//! trajectory and the feasibility report.

use super::check::report::FeasibilityReport;
use crate::dynamics::Energy;
use crate::job::PlannerKind;
use crate::kinematics::IkBranch;
use crate::trajectory::{MotionSegment, Sample, SegmentKind, SegmentSummary};
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Where the platform stands for a task and the arm's start configuration there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Stop {
    /// Index of the task (0-based) in the job document.
    pub task: usize,
    /// Platform pose `[x m, y m, θ rad]` in the world.
    #[cfg_attr(
        feature = "service",
        schema(value_type = [f64; 3], min_items = 3, max_items = 3)
    )]
    pub platform: Vector3<f64>,
    /// Arm configuration q1..q6 at the task start [rad].
    #[cfg_attr(
        feature = "service",
        schema(value_type = [f64; 6], min_items = 6, max_items = 6)
    )]
    pub q_start: Vector6<f64>,
    /// IK branch `[K1, K2, K3]` of the arm on the task line, each +1 or −1: K1 = +1 when the
    /// wrist centre is on the +x1 side of joint 1 (no base flip), K2 = sign θ3 (elbow),
    /// K3 = sign θ5 (wrist flip).
    #[cfg_attr(
        feature = "service",
        schema(value_type = [i8; 3], min_items = 3, max_items = 3)
    )]
    pub branch: IkBranch,
}

/// A complete plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub planner: PlannerKind,
    pub seed: u64,
    pub solver_version: String,
    /// Whether every sample passed every check of the feasibility pass.
    pub feasible: bool,
    pub energy: Energy,
    /// Sum of the four wheel path lengths ("MRP path length" of Table 5.4) [m].
    pub wheel_path_m: f64,
    /// Path length of the platform centre [m].
    pub centre_path_m: f64,
    pub duration_s: f64,
    /// The tasks (0-based indices in the job document) in the order the plan serves them:
    /// the document's with `planner.order` given. Empty in plans stored before it was kept
    /// (they serve the document's order).
    #[serde(default)]
    pub order: Vec<usize>,
    /// One stop per task, in the order they are served (`order`).
    pub stops: Vec<Stop>,
    pub segments: Vec<SegmentSummary>,
    pub feasibility: FeasibilityReport,
    /// The optimizer's record (variables, energies before and after, saving); `None` for
    /// the benchmark.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimization: Option<super::optimized::OptimizationReport>,
    /// The energy–cycle-time curve, when the job asks for it (`planner.pareto_points`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pareto: Option<super::ParetoCurve>,
    /// The continuous motion, one entry per segment in the order of `segments`: the state at
    /// any instant follows from it ([`super::sample_at_rate`]). Empty in plans stored before
    /// it was kept.
    #[serde(default)]
    pub motion: Vec<MotionSegment>,
    pub samples: Vec<Sample>,
}

/// One segment's line of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct SegmentEnergy {
    /// Index of the task (0-based) the segment serves.
    pub task: usize,
    pub kind: SegmentKind,
    /// Duration of the segment [s].
    pub duration_s: f64,
    /// Energy drawn during the segment, arm plus platform [J].
    pub energy_j: f64,
    /// Physical lower bound at the same duration [J] (the plan's `segments[].lower_bound_j`).
    pub lower_bound_j: f64,
    /// Energy drawn by the arm [J].
    pub arm_j: f64,
    /// Energy drawn by the platform [J].
    pub platform_j: f64,
}

/// The summary `mmplan plan --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct PlanSummary {
    pub planner: PlannerKind,
    /// Whether every sample passed every check of the feasibility pass.
    pub feasible: bool,
    pub energy_j: EnergyTotals,
    /// Sum of the four wheel path lengths [m].
    pub wheel_path_m: f64,
    /// Path length of the platform centre [m].
    pub centre_path_m: f64,
    /// Duration of the whole plan [s].
    pub duration_s: f64,
    /// Per segment, in the order of the plan's `segments`.
    pub segments: Vec<SegmentEnergy>,
    /// The failing checks in one line (infeasible plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub infeasibility: Option<String>,
    /// Energy of the benchmark plan of the same job [J] (optimized plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub benchmark_energy_j: Option<f64>,
    /// Saving against the benchmark, a fraction of its energy (optimized plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub saving: Option<f64>,
    /// Why an optimized plan has no saving: the job has no feasible benchmark plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = String))]
    pub benchmark_unavailable: Option<String>,
    /// The tasks (0-based indices in the job document) in the order the plan serves them,
    /// when that is not the document's (`planner.order` optimize).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = Vec<u32>))]
    pub order: Option<Vec<usize>>,
    /// Energy of the benchmark plan serving the plan's order [J], when that is not the
    /// document's (optimized plans only; `benchmark_energy_j` serves the document's order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub benchmark_in_order_energy_j: Option<f64>,
    /// Saving against that benchmark plan, a fraction of its energy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub saving_in_order: Option<f64>,
}

/// Energy totals [J].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct EnergyTotals {
    /// Arm plus platform [J].
    pub total: f64,
    /// Energy drawn by the arm [J].
    pub arm: f64,
    /// Energy drawn by the platform [J].
    pub platform: f64,
}

impl From<Energy> for EnergyTotals {
    fn from(e: Energy) -> Self {
        EnergyTotals {
            total: e.total_j(),
            arm: e.arm_j,
            platform: e.platform_j,
        }
    }
}

impl Plan {
    /// Everything but the samples (for storage next to a trajectory that holds them).
    pub fn without_samples(&self) -> Plan {
        let Plan {
            planner,
            seed,
            solver_version,
            feasible,
            energy,
            wheel_path_m,
            centre_path_m,
            duration_s,
            order,
            stops,
            segments,
            feasibility,
            optimization,
            pareto,
            motion,
            samples: _,
        } = self;
        Plan {
            planner: *planner,
            seed: *seed,
            solver_version: solver_version.clone(),
            feasible: *feasible,
            energy: *energy,
            wheel_path_m: *wheel_path_m,
            centre_path_m: *centre_path_m,
            duration_s: *duration_s,
            order: order.clone(),
            stops: stops.clone(),
            segments: segments.clone(),
            feasibility: feasibility.clone(),
            optimization: optimization.clone(),
            pareto: pareto.clone(),
            motion: motion.clone(),
            samples: Vec::new(),
        }
    }

    pub fn summary(&self) -> PlanSummary {
        PlanSummary {
            planner: self.planner,
            feasible: self.feasible,
            energy_j: self.energy.into(),
            wheel_path_m: self.wheel_path_m,
            centre_path_m: self.centre_path_m,
            duration_s: self.duration_s,
            segments: self
                .segments
                .iter()
                .map(|s| SegmentEnergy {
                    task: s.task,
                    kind: s.kind,
                    duration_s: s.duration_s,
                    energy_j: s.energy.total_j(),
                    lower_bound_j: s.lower_bound_j,
                    arm_j: s.energy.arm_j,
                    platform_j: s.energy.platform_j,
                })
                .collect(),
            infeasibility: (!self.feasible).then(|| self.feasibility.describe()),
            benchmark_energy_j: self
                .optimization
                .as_ref()
                .and_then(|o| o.benchmark_energy_j),
            saving: self.optimization.as_ref().and_then(|o| o.saving),
            benchmark_unavailable: self
                .optimization
                .as_ref()
                .and_then(|o| o.benchmark_unavailable.clone()),
            order: self
                .order
                .iter()
                .enumerate()
                .any(|(k, &i)| k != i)
                .then(|| self.order.clone()),
            benchmark_in_order_energy_j: self
                .optimization
                .as_ref()
                .and_then(|o| o.benchmark_in_order_energy_j),
            saving_in_order: self.optimization.as_ref().and_then(|o| o.saving_in_order),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The API document declares a stop's vectors as flat arrays of 3 and 6 numbers.
    #[test]
    fn a_stop_serialises_its_vectors_as_flat_arrays() {
        let stop = Stop {
            task: 2,
            platform: Vector3::new(1.0, 2.0, 0.5),
            q_start: Vector6::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6),
            branch: [1, -1, 1],
        };
        assert_eq!(
            serde_json::to_value(&stop).unwrap(),
            serde_json::json!({
                "task": 2,
                "platform": [1.0, 2.0, 0.5],
                "q_start": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
                "branch": [1, -1, 1],
            })
        );
    }
}
