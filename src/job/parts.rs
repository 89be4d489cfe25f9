//! Validation of the parts of a job document that need nothing else: workspace, obstacle,
//! task and planner options. Field paths are relative to the part; the caller prefixes them.

use super::document::{ObstacleDoc, PlannerOptionsDoc, TaskDoc, WorkspaceDoc};
use super::domain::{BoxObstacle, PlannerOptions, Stage1Cost, Task, Workspace};
use super::limits::{
    MAX_CLEARANCE_M, MAX_CYCLE_TIME_S, MAX_ITERATIONS, MAX_PARETO_POINTS, MAX_TIME_BUDGET_S,
    SAMPLES_PER_SEGMENT,
};
use crate::validation::{ValidationErrors, Validator};
use nalgebra::{Vector2, Vector3};

impl TryFrom<WorkspaceDoc> for Workspace {
    type Error = ValidationErrors;
    /// Field paths are relative to the workspace object.
    fn try_from(d: WorkspaceDoc) -> Result<Workspace, ValidationErrors> {
        let mut v = Validator::new();
        let x = v.finite("x_min_m", d.x_min_m) & v.finite("x_max_m", d.x_max_m);
        let y = v.finite("y_min_m", d.y_min_m) & v.finite("y_max_m", d.y_max_m);
        if x {
            v.check(
                d.x_min_m < d.x_max_m,
                "x_max_m",
                "must be greater than x_min_m",
            );
        }
        if y {
            v.check(
                d.y_min_m < d.y_max_m,
                "y_max_m",
                "must be greater than y_min_m",
            );
        }
        v.positive("wall_height_m", d.wall_height_m);
        v.positive("wall_thickness_m", d.wall_thickness_m);
        v.finish(Workspace {
            x_min_m: d.x_min_m,
            x_max_m: d.x_max_m,
            y_min_m: d.y_min_m,
            y_max_m: d.y_max_m,
            wall_height_m: d.wall_height_m,
            wall_thickness_m: d.wall_thickness_m,
        })
    }
}

impl TryFrom<ObstacleDoc> for BoxObstacle {
    type Error = ValidationErrors;
    /// Field paths are relative to the obstacle object.
    fn try_from(d: ObstacleDoc) -> Result<BoxObstacle, ValidationErrors> {
        let mut v = Validator::new();
        v.all_finite("center_m", &d.center_m);
        for (i, s) in d.size_m.iter().enumerate() {
            v.positive(format!("size_m[{i}]"), *s);
        }
        v.finite("yaw_rad", d.yaw_rad);
        v.finish(BoxObstacle {
            center_xy_m: Vector2::from(d.center_m),
            size_m: Vector3::from(d.size_m),
            yaw_rad: d.yaw_rad,
        })
    }
}

/// Largest admissible approach distance d_task [m].
pub const MAX_APPROACH_DISTANCE_M: f64 = 1.0;

impl TryFrom<TaskDoc> for Task {
    type Error = ValidationErrors;
    /// Field paths are relative to the task object.
    fn try_from(d: TaskDoc) -> Result<Task, ValidationErrors> {
        let mut v = Validator::new();
        if v.all_finite("position_m", &d.position_m) {
            v.check(
                d.position_m[2] > 0.0,
                "position_m[2]",
                "must be above the floor (> 0)",
            );
        }
        v.finite("heading_rad", d.heading_rad);
        if v.positive("approach_distance_m", d.approach_distance_m) {
            v.check(
                d.approach_distance_m <= MAX_APPROACH_DISTANCE_M,
                "approach_distance_m",
                "must be at most 1 m",
            );
        }
        v.finish(Task {
            position_m: Vector3::from(d.position_m),
            heading_rad: d.heading_rad,
            approach_distance_m: d.approach_distance_m,
        })
    }
}

impl TryFrom<PlannerOptionsDoc> for PlannerOptions {
    type Error = ValidationErrors;
    /// Field paths are relative to the planner object. The safe distance is checked against
    /// the workspace separately (it needs the workspace).
    fn try_from(d: PlannerOptionsDoc) -> Result<PlannerOptions, ValidationErrors> {
        let mut v = Validator::new();
        if v.positive("time_budget_s", d.time_budget_s) {
            v.check(
                d.time_budget_s <= MAX_TIME_BUDGET_S,
                "time_budget_s",
                format!("must be at most {MAX_TIME_BUDGET_S} s"),
            );
        }
        v.positive("a_max_m_s2", d.a_max_m_s2);
        v.check(
            SAMPLES_PER_SEGMENT.contains(&d.samples_per_segment),
            "samples_per_segment",
            format!(
                "must be between {} and {} (is {})",
                SAMPLES_PER_SEGMENT.start(),
                SAMPLES_PER_SEGMENT.end(),
                d.samples_per_segment
            ),
        );
        if v.non_negative("singularity_margin", d.singularity_margin) {
            v.check(
                d.singularity_margin <= 1.0,
                "singularity_margin",
                "must be at most 1",
            );
        }
        v.non_negative("tipping_margin_n", d.tipping_margin_n);
        if v.non_negative("clearance_m", d.clearance_m) {
            v.check(
                d.clearance_m <= MAX_CLEARANCE_M,
                "clearance_m",
                format!("must be at most {MAX_CLEARANCE_M} m"),
            );
        }
        if let Some(s) = d.benchmark_safe_distance_m {
            v.positive("benchmark_safe_distance_m", s);
        }
        v.check(
            MAX_ITERATIONS.contains(&d.max_iterations),
            "max_iterations",
            format!(
                "must be between {} and {} (is {})",
                MAX_ITERATIONS.start(),
                MAX_ITERATIONS.end(),
                d.max_iterations
            ),
        );
        if let Some(t) = d.cycle_time_s
            && v.positive("cycle_time_s", t)
        {
            v.check(
                t <= MAX_CYCLE_TIME_S,
                "cycle_time_s",
                format!("must be at most {MAX_CYCLE_TIME_S} s"),
            );
        }
        v.check(
            MAX_PARETO_POINTS >= d.pareto_points,
            "pareto_points",
            format!(
                "must be at most {MAX_PARETO_POINTS} (is {})",
                d.pareto_points
            ),
        );
        v.finish(PlannerOptions {
            kind: d.kind,
            seed: d.seed,
            initial: d.initial,
            time_budget_s: d.time_budget_s,
            a_max_m_s2: d.a_max_m_s2,
            samples_per_segment: d.samples_per_segment,
            singularity_margin: d.singularity_margin,
            tipping_margin_n: d.tipping_margin_n,
            clearance_m: d.clearance_m,
            benchmark_safe_distance_m: d.benchmark_safe_distance_m,
            max_iterations: d.max_iterations,
            speed_shaping: d.speed_shaping,
            stage1_cost: d.stage1_cost.unwrap_or(if d.cycle_time_s.is_some() {
                Stage1Cost::Energy
            } else {
                Stage1Cost::PathLength
            }),
            cycle_time_s: d.cycle_time_s,
            objective: d.objective,
            on_time_budget: d.on_time_budget,
            pareto_points: d.pareto_points,
            order: d.order,
            durations: d.durations,
        })
    }
}
