//! The plan a planner returns: stops, segments, energies, the sampled trajectory and the
//! feasibility report.

use super::FeasibilityReport;
use crate::dynamics::Energy;
use crate::job::PlannerKind;
use crate::kinematics::IkBranch;
use crate::trajectory::{Sample, SegmentKind, SegmentSummary};
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Where the platform stands for a task and the arm's start configuration there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    pub task: usize,
    /// Platform pose `[x m, y m, θ rad]`.
    pub platform: Vector3<f64>,
    /// Arm configuration at the task start [rad].
    pub q_start: Vector6<f64>,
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
    pub samples: Vec<Sample>,
}

/// One segment's line of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentEnergy {
    pub task: usize,
    pub kind: SegmentKind,
    pub duration_s: f64,
    pub energy_j: f64,
    /// Physical lower bound at the same duration [J] (see `SegmentSummary::lower_bound_j`).
    pub lower_bound_j: f64,
    pub arm_j: f64,
    pub platform_j: f64,
}

/// The summary `mmplan plan --json` prints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSummary {
    pub planner: PlannerKind,
    pub feasible: bool,
    pub energy_j: EnergyTotals,
    pub wheel_path_m: f64,
    pub centre_path_m: f64,
    pub duration_s: f64,
    pub segments: Vec<SegmentEnergy>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub infeasibility: Option<String>,
    /// Energy of the benchmark plan of the same job [J] (optimized plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub benchmark_energy_j: Option<f64>,
    /// Saving against the benchmark, a fraction of its energy (optimized plans only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saving: Option<f64>,
    /// Why an optimized plan has no saving: the job has no feasible benchmark plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub benchmark_unavailable: Option<String>,
}

/// Energy totals [J].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyTotals {
    pub total: f64,
    pub arm: f64,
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
            stops,
            segments,
            feasibility,
            optimization,
            pareto,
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
            stops: stops.clone(),
            segments: segments.clone(),
            feasibility: feasibility.clone(),
            optimization: optimization.clone(),
            pareto: pareto.clone(),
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
        }
    }
}
