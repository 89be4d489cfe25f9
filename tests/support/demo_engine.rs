//! The demo engine of the test server (`tests/support/demo_server.rs`): a slow, deterministic
//! stand-in planner, so that tests can run a real service process, kill it and restart it
//! with jobs whose duration they choose. It plans nothing: the platform drives straight lines
//! between the task points at 1 m/s while the arm holds a closed-form pose. Test code only:
//! the product binary never contains it.
//!
//! Document: `{"planner": "demo", "seed": 7, "tasks": [{"x_m": 1, "y_m": 2}],
//! "iterations": 10, "iteration_ms": 50}` (unknown fields rejected).
#![allow(dead_code)]

use mmplan::jobs::engine::{
    EnergySummary, EngineRejection, JobLimits, PlanContext, PlanEngine, PlanFailure, PlanOutput,
    Progress, ValidatedJob,
};
use mmplan::jobs::trajectory::{TrajectorySample, TrajectoryTable};
use mmplan::validation::{FieldError, ValidationErrors, Validator};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::time::Duration;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DemoTask {
    x_m: f64,
    y_m: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DemoJob {
    #[serde(default = "default_planner")]
    planner: String,
    #[serde(default)]
    seed: u64,
    tasks: Vec<DemoTask>,
    #[serde(default = "default_iterations")]
    iterations: u32,
    #[serde(default)]
    iteration_ms: u64,
}

fn default_planner() -> String {
    "demo".to_string()
}
fn default_iterations() -> u32 {
    5
}

/// The demo engine.
#[derive(Debug, Clone)]
pub struct DemoEngine {
    limits: JobLimits,
}

impl DemoEngine {
    pub fn new(limits: JobLimits) -> Self {
        Self { limits }
    }
}

/// Straight lines at 1 m/s from the origin through `points_m`, sampled every `dt_s`; the arm
/// follows `q_j(t) = 0.1·j·sin(t)` (so qd, qdd are its closed-form derivatives).
pub fn straight_line_trajectory(points_m: &[[f64; 2]], dt_s: f64) -> TrajectoryTable {
    let mut samples = Vec::new();
    let mut t0_s = 0.0;
    let mut from = [0.0, 0.0];
    for (segment, to) in points_m.iter().enumerate() {
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let length_m = dx.hypot(dy);
        let steps = ((length_m / dt_s).ceil() as usize).max(1);
        let (ux, uy) = if length_m > 0.0 {
            (dx / length_m, dy / length_m)
        } else {
            (0.0, 0.0)
        };
        for k in 0..=steps {
            let s_m = length_m * k as f64 / steps as f64;
            let t_s = t0_s + s_m;
            let moving = k < steps;
            samples.push(TrajectorySample {
                segment: segment as u32,
                time_s: t_s,
                platform_pose_world: [from[0] + ux * s_m, from[1] + uy * s_m, 0.0],
                platform_velocity_world: if moving { [ux, uy, 0.0] } else { [0.0; 3] },
                platform_acceleration_world: [0.0; 3],
                q_rad: std::array::from_fn(|j| 0.1 * (j + 1) as f64 * t_s.sin()),
                qd_rad_s: std::array::from_fn(|j| 0.1 * (j + 1) as f64 * t_s.cos()),
                qdd_rad_s2: std::array::from_fn(|j| -0.1 * (j + 1) as f64 * t_s.sin()),
                power_arm_w: 5.0,
                power_platform_w: if moving { 40.0 } else { 2.0 },
            });
        }
        t0_s += length_m;
        from = *to;
    }
    TrajectoryTable::new(samples)
}

fn invalid(field: &str, rule: impl Into<String>) -> EngineRejection {
    EngineRejection::Invalid(ValidationErrors(vec![FieldError {
        field: field.to_string(),
        rule: rule.into(),
    }]))
}

impl PlanEngine for DemoEngine {
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection> {
        let value: serde_json::Value =
            serde_json::from_slice(body).map_err(|e| EngineRejection::Malformed(e.to_string()))?;
        let job: DemoJob =
            serde_json::from_value(value).map_err(|e| invalid("$", e.to_string()))?;
        let mut v = Validator::new();
        v.check(!job.tasks.is_empty(), "tasks", "must not be empty");
        v.check(
            job.tasks.len() <= self.limits.max_tasks,
            "tasks",
            format!("must have at most {} tasks", self.limits.max_tasks),
        );
        for (i, t) in job.tasks.iter().enumerate() {
            v.finite(format!("tasks[{i}].x_m"), t.x_m);
            v.finite(format!("tasks[{i}].y_m"), t.y_m);
        }
        v.check(
            (1..=10_000).contains(&job.iterations),
            "iterations",
            "must be 1..=10000",
        );
        v.check(
            job.iteration_ms <= 10_000,
            "iteration_ms",
            "must be at most 10000",
        );
        v.check(job.planner == "demo", "planner", "must be \"demo\"");
        v.finish(()).map_err(EngineRejection::Invalid)?;
        Ok(ValidatedJob {
            document: serde_json::to_value(&job).expect("a job serialises"),
            seed: job.seed,
            planner: job.planner,
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanOutput, PlanFailure> {
        let doc: DemoJob = serde_json::from_value(job.document.clone())
            .map_err(|e| PlanFailure::Internal(format!("stored document: {e}")))?;
        let segments = doc.tasks.len() as u32;
        for iteration in 1..=u64::from(doc.iterations) {
            if ctx.cancelled() {
                return Err(PlanFailure::Cancelled);
            }
            std::thread::sleep(Duration::from_millis(doc.iteration_ms));
            ctx.report(Progress {
                stage: "demo".into(),
                segment: Some((iteration % u64::from(segments)) as u32 + 1),
                segments: Some(segments),
                iteration,
                best_cost: Some(100.0 / iteration as f64),
                evaluations: iteration * 10,
            });
        }
        let points: Vec<[f64; 2]> = doc.tasks.iter().map(|t| [t.x_m, t.y_m]).collect();
        let trajectory = straight_line_trajectory(&points, 0.1);
        let platform_j = 40.0 * trajectory.duration_s();
        let arm_j = 5.0 * trajectory.duration_s();
        let total_j = arm_j + platform_j;
        Ok(PlanOutput {
            plan: json!({ "planner": "demo", "seed": job.seed, "segments": segments,
                          "energy_j": { "total": total_j, "arm": arm_j, "platform": platform_j } }),
            history: json!({ "stages": [{ "stage": "demo", "best_cost": [100.0, 50.0] }] }),
            energy: EnergySummary {
                total_j,
                arm_j,
                platform_j,
                benchmark_j: Some(total_j * 1.25),
                saving: Some(0.2),
            },
            trajectory,
            artifacts: Vec::new(),
        })
    }
}
