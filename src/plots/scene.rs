//! The geometry of the top view in world coordinates [m]: walls, obstacles, tasks, platform
//! footprints and paths, with every non-finite point left out.

use crate::job::{BoxObstacle, Job, Task};
use crate::planning::Plan;
use nalgebra::Vector3;

pub type Xy = (f64, f64);

/// (x, y) in the world of a point given in the platform frame, at platform pose
/// `[x m, y m, θ rad]`: `p + Rz(θ) · r` restricted to the floor (3.1).
pub fn world_xy_m(platform: &Vector3<f64>, in_platform: &Vector3<f64>) -> Xy {
    let (s, c) = platform.z.sin_cos();
    (
        platform.x + c * in_platform.x - s * in_platform.y,
        platform.y + s * in_platform.x + c * in_platform.y,
    )
}

/// The platform drawn at one pose: footprint corners, arm base and centre.
#[derive(Debug, Clone, PartialEq)]
pub struct PlatformMark {
    pub corners: [Xy; 4],
    pub arm_base: Xy,
    pub centre: Xy,
}

/// A task: its point and an arrow along the approach direction ending at it.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskMark {
    pub point: Xy,
    pub tail: Xy,
    /// The arrow head: tip (= point) and its two back corners.
    pub head: [Xy; 3],
}

/// Shortest drawn approach arrow [m]; d_task is often only 0.1 m.
pub const MIN_ARROW_M: f64 = 0.25;
const HEAD_LENGTH_M: f64 = 0.09;
const HEAD_HALF_WIDTH_M: f64 = 0.045;

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The inner workspace rectangle `[(x_min, y_min), (x_max, y_max)]`.
    pub workspace: [Xy; 2],
    /// The four walls outside it, as rectangles.
    pub walls: [[Xy; 2]; 4],
    pub obstacles: Vec<[Xy; 4]>,
    pub tasks: Vec<TaskMark>,
    /// Per task, its place (1-based) in the order the plan serves the tasks, where that is
    /// not the document's order; empty otherwise.
    pub visits: Vec<usize>,
    pub start: Option<PlatformMark>,
    /// The job's end pose, if it has one.
    pub end: Option<PlatformMark>,
    /// One per stop with a finite pose, with the stop's task index.
    pub stops: Vec<(usize, PlatformMark)>,
    pub centre_path: Vec<Xy>,
    pub wheel_paths: [Vec<Xy>; 4],
}

fn finite(p: &Xy) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

fn platform_mark(job: &Job, pose: &Vector3<f64>) -> Option<PlatformMark> {
    if !pose.iter().all(|v| v.is_finite()) {
        return None;
    }
    let platform = &job.robot().platform;
    let (hx, hy) = (platform.half_x_m, platform.half_y_m);
    let corner = |sx: f64, sy: f64| world_xy_m(pose, &Vector3::new(sx * hx, sy * hy, 0.0));
    Some(PlatformMark {
        corners: [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ],
        arm_base: world_xy_m(pose, &platform.arm_base_in_platform),
        centre: (pose.x, pose.y),
    })
}

/// Per task, its place (1-based) in `plan.order` when that is a reordering of the `n`
/// tasks; empty for the document's order.
fn visits(plan: &crate::planning::Plan, n: usize) -> Vec<usize> {
    let reordered = plan.order.len() == n && plan.order.iter().enumerate().any(|(k, &i)| k != i);
    if !reordered {
        return Vec::new();
    }
    let mut visits = vec![0; n];
    for (k, &i) in plan.order.iter().enumerate() {
        visits[i] = k + 1;
    }
    visits
}

fn obstacle_corners(b: &BoxObstacle) -> [Xy; 4] {
    let c = b.center_xy_m();
    let h = b.half_extents_m();
    let pose = Vector3::new(c.x, c.y, b.yaw_rad());
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(sx, sy)| world_xy_m(&pose, &Vector3::new(sx * h.x, sy * h.y, 0.0)))
}

fn task_mark(task: &Task) -> TaskMark {
    let p = task.position_m();
    let d = task.approach_direction();
    let length = task.approach_distance_m().max(MIN_ARROW_M);
    let at = |back: f64, side: f64| (p.x - back * d.x - side * d.y, p.y - back * d.y + side * d.x);
    TaskMark {
        point: (p.x, p.y),
        tail: at(length, 0.0),
        head: [
            (p.x, p.y),
            at(HEAD_LENGTH_M, HEAD_HALF_WIDTH_M),
            at(HEAD_LENGTH_M, -HEAD_HALF_WIDTH_M),
        ],
    }
}

/// Append `p` unless it is non-finite or repeats the last point (the platform stands still
/// during arm segments).
fn push_point(path: &mut Vec<Xy>, p: Xy) {
    if finite(&p)
        && path
            .last()
            .is_none_or(|q| (q.0 - p.0).hypot(q.1 - p.1) > 1e-6)
    {
        path.push(p);
    }
}

impl Scene {
    pub fn new(job: &Job, plan: &Plan) -> Scene {
        let w = job.workspace();
        let t = w.wall_thickness_m();
        let (x0, x1, y0, y1) = (w.x_min_m(), w.x_max_m(), w.y_min_m(), w.y_max_m());
        let mut centre_path = Vec::new();
        let mut wheel_paths: [Vec<Xy>; 4] = Default::default();
        let wheels = &job.robot().platform.wheels_in_platform;
        for s in &plan.samples {
            push_point(&mut centre_path, (s.platform.x, s.platform.y));
            for (path, wheel) in wheel_paths.iter_mut().zip(wheels) {
                push_point(path, world_xy_m(&s.platform, wheel));
            }
        }
        Scene {
            workspace: [(x0, y0), (x1, y1)],
            walls: [
                [(x0 - t, y0 - t), (x0, y1 + t)],
                [(x1, y0 - t), (x1 + t, y1 + t)],
                [(x0, y0 - t), (x1, y0)],
                [(x0, y1), (x1, y1 + t)],
            ],
            obstacles: job.obstacles().iter().map(obstacle_corners).collect(),
            tasks: job.tasks().iter().map(task_mark).collect(),
            visits: visits(plan, job.tasks().len()),
            start: platform_mark(job, &job.start_platform()),
            end: job.end_platform().and_then(|e| platform_mark(job, &e)),
            stops: plan
                .stops
                .iter()
                .filter_map(|s| platform_mark(job, &s.platform).map(|m| (s.task, m)))
                .collect(),
            centre_path,
            wheel_paths,
        }
    }

    /// Every point drawn, for the axis ranges.
    pub fn points(&self) -> Vec<Xy> {
        let mut all: Vec<Xy> = self.walls.iter().flatten().copied().collect();
        all.extend(self.obstacles.iter().flatten());
        for t in &self.tasks {
            all.extend([t.point, t.tail]);
        }
        let marks = self.start.iter().chain(&self.end);
        for m in marks.chain(self.stops.iter().map(|(_, m)| m)) {
            all.extend(m.corners);
        }
        all.extend(&self.centre_path);
        all.extend(self.wheel_paths.iter().flatten());
        all.retain(finite);
        all
    }
}
