//! The demo engine of the test server (`tests/support/demo_server.rs`): a slow, deterministic
//! stand-in planner, so that tests can run a real service process, kill it and restart it
//! with jobs whose duration they choose. It plans nothing: the platform drives straight lines
//! between the task points at 1 m/s while the arm holds a closed-form pose. Test code only:
//! the product binary never contains it.
//!
//! Document: `{"planner": "demo", "seed": 7, "tasks": [{"x_m": 1, "y_m": 2}],
//! "iterations": 10, "iteration_ms": 50}` (unknown fields rejected).
#![allow(dead_code)]

use mmplan::dynamics::Energy;
use mmplan::job::{Job, PlannerKind};
use mmplan::planning::optimized::ConvergenceHistory;
use mmplan::planning::{FeasibilityReport, Plan, PlanResult};
use mmplan::planning::{Progress, Stage};
use mmplan::render::{PlanRecord, TrajectorySample, TrajectoryTable};
use mmplan::runner::engine::{
    EngineRejection, PlanContext, PlanEngine, PlanFailure, ServiceLimits, ValidatedJob,
};
use mmplan::trajectory::{SegmentKind, SegmentSummary};
use mmplan::validation::{FieldError, ValidationErrors, Validator};
use serde::{Deserialize, Serialize};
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
    limits: ServiceLimits,
}

impl DemoEngine {
    pub fn new(limits: ServiceLimits) -> Self {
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

/// One platform move per drive of `table` (its samples of one segment index).
fn segments_of(table: &TrajectoryTable) -> Vec<SegmentSummary> {
    let mut segments: Vec<SegmentSummary> = Vec::new();
    for (i, s) in table.samples.iter().enumerate() {
        match segments.last_mut() {
            Some(last) if last.task == s.segment as usize => {
                last.samples[1] = i;
                last.duration_s = s.time_s - last.start_s;
            }
            _ => segments.push(SegmentSummary {
                task: s.segment as usize,
                kind: SegmentKind::PlatformMove,
                start_s: s.time_s,
                duration_s: 0.0,
                energy: Energy::default(),
                lower_bound_j: 0.0,
                min_clearance_m: None,
                samples: [i, i],
            }),
        }
    }
    for seg in &mut segments {
        seg.energy = Energy {
            arm_j: 5.0 * seg.duration_s,
            platform_j: 40.0 * seg.duration_s,
        };
    }
    segments
}

/// The job every synthetic record belongs to: thesis case 1 moved so that the platform
/// starts at the origin, heading along x (where the straight lines start).
pub fn record_job() -> Job {
    let text = include_str!("../../examples/thesis-case1.json");
    let limits = mmplan::job::JobLimits::default();
    let mut doc = Job::from_json_str(text, &limits)
        .expect("case 1 is valid")
        .document();
    let (dx, dy) = (doc.start.x_m, doc.start.y_m);
    doc.workspace.x_min_m -= dx;
    doc.workspace.x_max_m -= dx;
    doc.workspace.y_min_m -= dy;
    doc.workspace.y_max_m -= dy;
    for o in &mut doc.obstacles {
        o.center_m[0] -= dx;
        o.center_m[1] -= dy;
    }
    for t in &mut doc.tasks {
        t.position_m[0] -= dx;
        t.position_m[1] -= dy;
    }
    doc.start.x_m = 0.0;
    doc.start.y_m = 0.0;
    doc.start.theta_rad = 0.0;
    Job::from_document(doc, &limits).expect("case 1 moved is valid")
}

/// A record whose plan drives `table`; energies 5 W (arm) and 40 W (platform) over its
/// duration, and a benchmark plan of twice the energy (a saving of one half).
pub fn record_of(table: &TrajectoryTable, seed: u64) -> PlanRecord {
    let job = record_job();
    let duration_s = table.duration_s();
    let energy = Energy {
        arm_j: duration_s * 5.0,
        platform_j: duration_s * 40.0,
    };
    let plan = Plan {
        planner: PlannerKind::Benchmark,
        seed,
        solver_version: "test".into(),
        feasible: true,
        energy,
        wheel_path_m: 4.0 * duration_s,
        centre_path_m: duration_s,
        duration_s,
        order: Vec::new(),
        stops: Vec::new(),
        segments: segments_of(table),
        feasibility: FeasibilityReport {
            feasible: true,
            samples_checked: table.samples.len(),
            violations: Vec::new(),
            min_sigma_on_task_lines: 1.0,
            min_edge_force_n: 100.0,
            max_task_line_deviation_m: 0.0,
            min_clearance_m: None,
            required_clearance_m: 0.0,
        },
        optimization: None,
        pareto: None,
        // A stand-in plan has stored samples only: no continuous motion to sample at a rate.
        motion: Vec::new(),
        samples: table.to_samples(job.robot()),
    };
    let benchmark = Plan {
        energy: Energy {
            arm_j: 2.0 * energy.arm_j,
            platform_j: 2.0 * energy.platform_j,
        },
        ..plan.clone()
    };
    PlanRecord {
        job,
        result: PlanResult {
            plan,
            history: ConvergenceHistory::default(),
            benchmark: Some(benchmark),
        },
    }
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
            serde_json::from_slice(body).map_err(|e| EngineRejection::Malformed(e.into()))?;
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
            document: serde_json::to_string(&job)
                .expect("a job serialises")
                .into(),
            seed: job.seed,
            planner: job.planner,
        })
    }

    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure> {
        let doc: DemoJob = serde_json::from_str(&job.document)
            .map_err(|e| PlanFailure::internal(format!("stored document: {e}")))?;
        let segments = doc.tasks.len() as u32;
        for iteration in 1..=u64::from(doc.iterations) {
            if ctx.cancelled() {
                return Err(PlanFailure::Cancelled);
            }
            std::thread::sleep(Duration::from_millis(doc.iteration_ms));
            ctx.report(&Progress {
                stage: Stage::SegmentOptimization,
                segment: Some((iteration % u64::from(segments)) as u32 + 1),
                segments: Some(segments),
                iteration,
                best_cost: Some(100.0 / iteration as f64),
                evaluations: iteration * 10,
            });
        }
        let points: Vec<[f64; 2]> = doc.tasks.iter().map(|t| [t.x_m, t.y_m]).collect();
        Ok(record_of(&straight_line_trajectory(&points, 0.1), job.seed))
    }

    /// Every record of this engine belongs to the one synthetic job.
    fn stored_job(&self, _document: &str) -> Result<Job, String> {
        Ok(record_job())
    }
}
