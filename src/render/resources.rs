//! The JSON resources of a finished plan (`/plan`, `/history`) and its energy figures.

use super::record::PlanRecord;
use crate::planning::PlanResult;
use serde::{Deserialize, Serialize};
use serde_json::Value;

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

/// Body of `GET /v1/jobs/{id}/plan`: the plan without its samples (the trajectory serves
/// them), with its summary.
pub fn plan_json(record: &PlanRecord) -> Vec<u8> {
    let plan = &record.result.plan;
    let mut v = serde_json::to_value(plan.without_samples()).expect("a plan serialises");
    if let Some(o) = v.as_object_mut() {
        o.remove("samples");
        o.insert(
            "summary".into(),
            serde_json::to_value(plan.summary()).expect("a summary serialises"),
        );
    }
    v.to_string().into_bytes()
}

/// Body of `GET /v1/jobs/{id}/history`: the convergence histories (`stage1` and
/// `segments`, both empty for the benchmark planner).
pub fn history_json(record: &PlanRecord) -> Vec<u8> {
    let v: Value = serde_json::to_value(&record.result.history).expect("a history serialises");
    v.to_string().into_bytes()
}
