//! The JSON resources of a finished plan (`/plan`, `/motion`, `/history`) and its energy
//! figures.

use super::record::PlanRecord;
use crate::dynamics::Energy;
use crate::job::PlannerKind;
use crate::planning::optimized::OptimizationReport;
use crate::planning::{FeasibilityReport, ParetoCurve, Plan, PlanResult, PlanSummary, Stop};
use crate::trajectory::{MotionSegment, SegmentSummary};
use serde::{Deserialize, Serialize};

/// Energy totals of one plan [J]; `saving` is the fraction (benchmark − total)/benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergySummary {
    pub total_j: f64,
    pub arm_j: f64,
    pub platform_j: f64,
    pub benchmark_j: Option<f64>,
    pub saving: Option<f64>,
}

/// The energy figures of a result (the energy metrics of dashboards).
pub fn energy_summary(result: &PlanResult) -> EnergySummary {
    let e = result.plan.energy;
    let comparison = result.benchmark_comparison();
    EnergySummary {
        total_j: e.total_j(),
        arm_j: e.arm_j,
        platform_j: e.platform_j,
        benchmark_j: comparison.map(|c| c.benchmark_j),
        saving: comparison.map(|c| c.saving).filter(|s| s.is_finite()),
    }
}

/// The plan of a succeeded job, the body of `GET /v1/jobs/{id}/plan`: the plan without its
/// samples and its continuous motion (the trajectory and the motion downloads serve them),
/// with its summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = Plan))]
pub struct PlanBody<'a> {
    pub planner: PlannerKind,
    /// Seed of every random choice of the planner, 0..=2^64−1.
    #[cfg_attr(
        feature = "service",
        schema(format = "uint64", maximum = 18446744073709551615.0)
    )]
    pub seed: u64,
    /// Version of mmplan that made the plan.
    pub solver_version: &'a str,
    /// Whether every sample passed every check of the feasibility pass.
    pub feasible: bool,
    /// Energy drawn by the whole plan [J].
    pub energy: Energy,
    /// Sum of the four wheel path lengths ("MRP path length" of Table 5.4) [m].
    pub wheel_path_m: f64,
    /// Path length of the platform centre [m].
    pub centre_path_m: f64,
    /// Duration of the whole plan [s].
    pub duration_s: f64,
    /// The tasks (0-based indices in the job document) in the order the plan serves them.
    pub order: &'a [usize],
    /// One stop per task, in the order they are served (`order`), each naming its task.
    pub stops: &'a [Stop],
    /// The segments in execution order (4.4.1).
    pub segments: &'a [SegmentSummary],
    pub feasibility: &'a FeasibilityReport,
    /// The optimizer's record (variables, energies before and after, saving); absent for
    /// the benchmark planner.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = OptimizationReport))]
    pub optimization: Option<&'a OptimizationReport>,
    /// The energy–cycle-time curve, when the job asks for it (`planner.pareto_points`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = ParetoCurve))]
    pub pareto: Option<&'a ParetoCurve>,
    /// Energies per segment and in total, and the saving against the benchmark.
    pub summary: PlanSummary,
}

impl<'a> PlanBody<'a> {
    /// Every field of `plan` but its samples and motion, and its summary.
    pub fn new(plan: &'a Plan) -> Self {
        // Named one by one, so that a field added to the plan has to be placed here too.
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
            motion: _,
            samples: _,
        } = plan;
        PlanBody {
            planner: *planner,
            seed: *seed,
            solver_version,
            feasible: *feasible,
            energy: *energy,
            wheel_path_m: *wheel_path_m,
            centre_path_m: *centre_path_m,
            duration_s: *duration_s,
            order,
            stops,
            segments,
            feasibility,
            optimization: optimization.as_ref(),
            pareto: pareto.as_ref(),
            summary: plan.summary(),
        }
    }
}

/// Body of `GET /v1/jobs/{id}/plan`: [`PlanBody`].
pub fn plan_json(record: &PlanRecord) -> Vec<u8> {
    serde_json::to_vec(&PlanBody::new(&record.result.plan)).expect("a plan serialises")
}

/// The continuous motion of a plan, the body of `GET /v1/jobs/{id}/motion`: the state at
/// any instant of `[0, duration_s]` follows from it (`docs/service.md`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = Motion))]
pub struct MotionBody<'a> {
    /// Duration of the whole plan [s].
    pub duration_s: f64,
    /// The segments in execution order, as the plan's `segments`.
    pub segments: &'a [MotionSegment],
}

/// Body of `GET /v1/jobs/{id}/motion` ([`MotionBody`]); `None` for a plan stored before its
/// motion was kept.
pub fn motion_json(record: &PlanRecord) -> Option<Vec<u8>> {
    let plan = &record.result.plan;
    (!plan.motion.is_empty()).then(|| {
        serde_json::to_vec(&MotionBody {
            duration_s: plan.duration_s,
            segments: &plan.motion,
        })
        .expect("a motion serialises")
    })
}

/// Body of `GET /v1/jobs/{id}/history`: the convergence histories (`stage1` and
/// `segments`, both empty for the benchmark planner), the API document's `History`.
pub fn history_json(record: &PlanRecord) -> Vec<u8> {
    serde_json::to_vec(&record.result.history).expect("a history serialises")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::record::case1_benchmark_record;
    use serde_json::Value;

    /// The plan body is the stored plan with every field but its samples and motion, and its
    /// summary.
    #[test]
    fn the_plan_body_is_the_plan_without_its_samples_and_motion_with_its_summary() {
        let record = case1_benchmark_record();
        let plan = &record.result.plan;
        let mut expected = serde_json::to_value(plan).unwrap();
        let fields = expected.as_object_mut().unwrap();
        assert!(fields.remove("samples").is_some());
        assert!(fields.remove("motion").is_some());
        fields.insert(
            "summary".into(),
            serde_json::to_value(plan.summary()).unwrap(),
        );
        let body: Value = serde_json::from_slice(&plan_json(&record)).unwrap();
        assert_eq!(body, expected);
    }
}
