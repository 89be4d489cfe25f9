//! The fixed-waypoint benchmark planner of Section 5.1 — what the robot does today, and the
//! yardstick every optimized plan is measured against.
//!
//! Rules (the thesis leaves the numbers open; these make all six thesis cases feasible and
//! land within a few per cent of Table 5.4's benchmark path length):
//! * **Alignment.** At each task the platform faces the task (θ_mrp = θ_task, platform x
//!   along the approach direction) and the arm base sits on the approach line, a distance
//!   `L_m,4 + κ · d_m` behind the task point, with d_m the horizontal reach of (4.3) at the
//!   task height and κ = [`BenchmarkRules::reach_fraction`] (0.6).
//! * **Safe line.** The platform drives between tasks on a safe line whose centre lies
//!   [`BenchmarkRules::safe_distance_m`] (1.2 m) from the wall the task is behind; it
//!   approaches each stop straight along the approach direction and backs out to the safe
//!   line afterwards (also after the last task).
//! * Paths with p5 = 0 (4.12), linear s(t), durations by (4.29)–(4.31); the arm rests in
//!   q_rest while the platform moves and takes the IK branch nearest to q_rest whose task
//!   line is feasible.

use super::stops::arm_segments_at_stop;
use super::{Plan, PlanError, assemble_plan};
use crate::collision::CollisionWorld;
use crate::job::{Job, PlannerKind, Task};
use crate::math::wrap_pi;
use crate::robot::RobotModel;
use crate::trajectory::{
    QuarticPath, Segment, SegmentKind, SegmentMotion, TimeLaw, platform_move_duration_s,
};
use nalgebra::Vector3;

/// The benchmark's two free numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchmarkRules {
    /// Distance of the platform centre from the task's wall on the safe line [m].
    pub safe_distance_m: f64,
    /// Fraction κ of the horizontal reach d_m (4.3) between the shoulder and the wrist at
    /// the task point.
    pub reach_fraction: f64,
}

impl Default for BenchmarkRules {
    fn default() -> Self {
        BenchmarkRules {
            safe_distance_m: 1.2,
            reach_fraction: 0.6,
        }
    }
}

/// The platform pose at a task's stop: facing the task, arm base on the approach line.
pub fn benchmark_stop(model: &RobotModel, task: &Task, rules: &BenchmarkRules) -> Vector3<f64> {
    let theta = task.heading_rad();
    let dir = task.approach_direction();
    let shoulder_z = model.arm_base_height_m() + model.dh[0].d_m;
    let reach = model.dh[1].a_m + model.dh[3].d_m;
    let dz = task.position_m().z - shoulder_z;
    let d_m = (reach * reach - dz * dz).max(0.0).sqrt(); // (4.3), NOTES 6
    let base = task.position_m() - dir * (model.tool_length_m() + rules.reach_fraction * d_m);
    let offset = crate::math::rot_z(theta) * model.platform.arm_base_in_platform;
    Vector3::new(base.x - offset.x, base.y - offset.y, theta)
}

fn platform_segment(
    model: &RobotModel,
    task: usize,
    from: Vector3<f64>,
    to: Vector3<f64>,
    a_max: f64,
) -> Option<Segment> {
    let tf = platform_move_duration_s(model, &from, &to, a_max);
    (tf > crate::trajectory::MIN_MOVE_DURATION_S).then(|| Segment {
        task,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: QuarticPath::new(from, to, Vector3::zeros()),
            q: model.q_rest,
        },
        time_law: TimeLaw::linear(tf),
    })
}

/// The benchmark's segments for `job`, or the task and check that makes it infeasible.
pub fn benchmark_segments(
    job: &Job,
    rules: &BenchmarkRules,
    world: &CollisionWorld,
) -> Result<Vec<Segment>, PlanError> {
    let model = job.robot().as_ref();
    let mut data = model.create_data();
    let opts = job.planner();
    let a_max = opts.a_max_m_s2();
    let mut segments = Vec::new();
    let mut here = job.start_platform();
    for (i, task) in job.tasks().iter().enumerate() {
        let mut stop = benchmark_stop(model, task, rules);
        // Keep θ continuous: turn the short way from the current heading.
        stop.z = here.z + wrap_pi(stop.z - here.z);
        let (normal, edge) = job.workspace().edge_facing(&task.approach_direction().xy());
        let dir = task.approach_direction();
        let stop_distance = edge - normal.dot(&stop.xy());
        let back = (rules.safe_distance_m - stop_distance).max(0.0);
        let denom = normal.dot(&dir.xy()).max(1e-9);
        let safe = Vector3::new(
            stop.x - dir.x * back / denom,
            stop.y - dir.y * back / denom,
            stop.z,
        );
        segments.extend(platform_segment(model, i, here, safe, a_max));
        segments.extend(platform_segment(model, i, safe, stop, a_max));
        segments.extend(arm_segments_at_stop(job, world, &mut data, i, &stop)?);
        segments.extend(platform_segment(model, i, stop, safe, a_max));
        here = safe;
    }
    Ok(segments)
}

/// Plan `job` with the benchmark method and check the result.
pub fn plan_benchmark(job: &Job) -> Result<Plan, PlanError> {
    let rules = BenchmarkRules {
        safe_distance_m: job
            .planner()
            .benchmark_safe_distance_m()
            .unwrap_or(BenchmarkRules::default().safe_distance_m),
        ..BenchmarkRules::default()
    };
    let world = job.collision_world();
    let segments = benchmark_segments(job, &rules, &world)?;
    assemble_plan(job, PlannerKind::Benchmark, &segments, &world)
}
