//! The job document an MES POSTs: plain serde DTOs, exactly the JSON shape, no invariants.
//! [`crate::job::Job`] is the validated form (see `validate.rs`); the field reference with
//! units and defaults is `docs/job-document.md`.
//!
//! Every struct rejects unknown fields so that a misspelt option is an error, not a silent
//! default.

use super::domain::{
    Durations, InitialSolution, Objective, OnTimeBudget, PlannerKind, PlannerOptions, Stage1Cost,
    TaskOrder,
};
use crate::robot::RobotSpec;
use serde::{Deserialize, Serialize};

/// Default wall thickness [m] when `workspace.wall_thickness_m` is omitted.
pub const DEFAULT_WALL_THICKNESS_M: f64 = 0.1;
/// Default approach distance d_task of (4.1) [m] when `tasks[i].approach_distance_m` is
/// omitted. The thesis leaves d_task open (NOTES, "left open"); 0.1 m clears the 0.1 m walls
/// the thesis cases reach over without asking the arm for much extra reach.
pub const DEFAULT_APPROACH_DISTANCE_M: f64 = 0.1;

/// A complete job: the workspace, its obstacles, where the platform starts, the tasks (in
/// execution order unless `planner.order` is `optimize`), optionally where the platform
/// ends, a robot description, and planner options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct JobDocument {
    /// The walled floor area the platform stays in.
    pub workspace: WorkspaceDoc,
    /// Boxes standing on the floor; default none.
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(max_items = 256))]
    pub obstacles: Vec<ObstacleDoc>,
    /// Platform pose at the start.
    pub start: StartDoc,
    /// The tasks; at least one. Executed in this order unless `planner.order` is
    /// `optimize`; `tasks[i].after` lists the tasks task i must follow.
    #[cfg_attr(feature = "service", schema(min_items = 1, max_items = 64))]
    pub tasks: Vec<TaskDoc>,
    /// Platform pose the plan must end at, the arm at rest (after the last task); absent:
    /// the plan ends where the last task leaves the platform. May equal `start`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<EndDoc>,
    /// Robot description; `null` or absent means the built-in VinciTech robot (Appendix B).
    #[serde(default)]
    pub robot: Option<RobotSpec>,
    /// Planner options; absent means all defaults.
    #[serde(default)]
    pub planner: PlannerOptionsDoc,
}

/// The rectangular floor area the platform must stay in, walled on all four edges (5.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct WorkspaceDoc {
    /// Lower x bound of the floor area [m], below `x_max_m`.
    pub x_min_m: f64,
    /// Upper x bound of the floor area [m].
    pub x_max_m: f64,
    /// Lower y bound of the floor area [m], below `y_max_m`.
    pub y_min_m: f64,
    /// Upper y bound of the floor area [m].
    pub y_max_m: f64,
    /// Height of the walls standing just outside each edge [m], > 0 (0.5 in the thesis).
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub wall_height_m: f64,
    /// Thickness of the walls [m]; default 0.1.
    #[serde(default = "default_wall_thickness_m")]
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, default = default_wall_thickness_m))]
    pub wall_thickness_m: f64,
}

/// A box standing on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct ObstacleDoc {
    /// Centre of the footprint `[x, y]` in the world [m].
    #[cfg_attr(feature = "service", schema(min_items = 2, max_items = 2))]
    pub center_m: [f64; 2],
    /// Size `[x, y, z]` along the box's own axes [m], each > 0; z is the height.
    #[cfg_attr(feature = "service", schema(min_items = 3, max_items = 3))]
    pub size_m: [f64; 3],
    /// Rotation of the box about the vertical axis [rad]; default 0.
    #[serde(default)]
    pub yaw_rad: f64,
}

/// The platform pose `[x, y, θ]` at the start (footprint centre, heading of the platform x axis).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct StartDoc {
    /// x of the footprint centre in the world [m].
    pub x_m: f64,
    /// y of the footprint centre in the world [m].
    pub y_m: f64,
    /// Heading of the platform x axis [rad].
    pub theta_rad: f64,
}

/// The platform pose `[x, y, θ]` a plan must end at (footprint centre, heading of the
/// platform x axis), the arm at rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct EndDoc {
    /// x of the footprint centre in the world [m].
    pub x_m: f64,
    /// y of the footprint centre in the world [m].
    pub y_m: f64,
    /// Heading of the platform x axis [rad] (reached up to whole turns).
    pub theta_rad: f64,
}

/// One task motion (4.1)–(4.2): the tool tip moves in a straight line along the horizontal
/// approach direction from `approach_distance_m` in front of `position_m` to `position_m`
/// and back.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct TaskDoc {
    /// Task position r_task `[x, y, z]` in the world [m]; z above the floor (> 0).
    #[cfg_attr(feature = "service", schema(min_items = 3, max_items = 3))]
    pub position_m: [f64; 3],
    /// θ_task [rad]: approach direction `(cos θ, sin θ, 0)` and tool orientation.
    pub heading_rad: f64,
    /// d_task of (4.1) [m], in (0, 1]; default 0.1.
    #[serde(default = "default_approach_distance_m")]
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, maximum = 1.0, default = default_approach_distance_m))]
    pub approach_distance_m: f64,
    /// Indices (0-based, in `tasks`) of the tasks this task must follow; default none.
    /// Each names another task, and the relation must leave an order (no cycle); with
    /// `planner.order` `given` the document's order must keep it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub after: Vec<usize>,
}

/// Planner options. Every field may be omitted; the defaults are documented per field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct PlannerOptionsDoc {
    /// `benchmark` (the fixed waypoint method of 5.1) or `optimized` (Chapter 4);
    /// default `optimized`.
    pub kind: PlannerKind,
    /// Seed of every random choice, 0..=2^64−1; default 0.
    #[cfg_attr(
        feature = "service",
        schema(format = "uint64", maximum = 18446744073709551615.0)
    )]
    pub seed: u64,
    /// Initial solution of the optimizer (Table 5.7): `fixed` or `random`; default `fixed`.
    pub initial: InitialSolution,
    /// Time budget [s], in (0, 3600]; default 60: a safety cap on the job's cost, measured
    /// in CPU time of the job's own planning threads (the service, `mmplan plan`). The
    /// iteration caps and convergence rules end every search in normal operation, so the same
    /// job and seed give the same plan however busy the host; a plan the budget cuts short
    /// is marked `truncated` (see `on_time_budget`).
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0, maximum = 3600.0))]
    pub time_budget_s: f64,
    /// The parameter a_max of the thesis' duration rule (4.29)–(4.31) [m/s²]: each move's
    /// duration is `√(6 d / a_max)` for its distance d (the peak acceleration of the
    /// rest-to-rest cubic of that duration). It is not a limit: stage 2 reshapes the speed
    /// within each duration and may exceed it; the robot's acceleration limits are
    /// `robot.limits`. Default 3.0 (derived from Table 5.5 in NOTES).
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub a_max_m_s2: f64,
    /// Samples along each trajectory segment, in 11..=2001; default 101.
    #[cfg_attr(feature = "service", schema(minimum = 11, maximum = 2001))]
    pub samples_per_segment: usize,
    /// Smallest admissible singular value of the arm Jacobian during task motions, in
    /// [0, 1]; default 0.01.
    #[cfg_attr(feature = "service", schema(minimum = 0.0, maximum = 1.0))]
    pub singularity_margin: f64,
    /// Smallest admissible wheel normal force (Appendix A) [N], ≥ 0; default 20.
    #[cfg_attr(feature = "service", schema(minimum = 0.0))]
    pub tipping_margin_n: f64,
    /// Smallest admissible distance [m] between the robot (platform box and arm capsules) and
    /// the walls, the obstacles, the floor and, for the arm, its own platform, held over
    /// continuous time, in [0, 0.5]; default 0.02 — twice the ±10 mm a localised
    /// omnidirectional platform typically repeats a pose to, so that a plan stays clear
    /// when the robot follows it with that error.
    #[cfg_attr(feature = "service", schema(minimum = 0.0, maximum = 0.5))]
    pub clearance_m: f64,
    /// The benchmark's safe distance from the workspace edge (5.1) [m]; `null` (default)
    /// lets the planner choose; > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub benchmark_safe_distance_m: Option<f64>,
    /// Iteration cap n_max of each optimization, in 1..=100000; default 400. A search whose
    /// best candidate is still infeasible at the cap searches on up to 400 iterations.
    #[cfg_attr(feature = "service", schema(minimum = 1, maximum = 100000))]
    pub max_iterations: u32,
    /// Let stage 2 reshape each move's speed profile with the quintic term c (an extension
    /// beyond the thesis' variables); `false` restricts stage 2 to the thesis' p5 and b3.
    /// Default true.
    pub speed_shaping: bool,
    /// What stage 1 minimises: `path_length` (4.17) or `energy` (estimated with the thesis'
    /// initial time laws). Default: `path_length`, as in the thesis, without a
    /// `cycle_time_s`; `energy` with one, where the durations leave the arm's geometry (the
    /// stops) as what decides the energy.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stage1_cost: Option<Stage1Cost>,
    /// Takt time [s]: the plan's total duration must not exceed it, in (0, 86400]. With
    /// it the optimizer chooses every segment's duration together with its shape for the
    /// least energy; without it (`null`, default) durations follow the thesis' rule
    /// (4.29)–(4.31).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[cfg_attr(
        feature = "service",
        schema(exclusive_minimum = 0.0, maximum = 86400.0)
    )]
    pub cycle_time_s: Option<f64>,
    /// What the plan minimises: `energy` (default) or `time` — the shortest cycle time
    /// the robot's limits and the tipping margin allow on the chosen paths (time-optimal
    /// path parametrisation), reported with its energy.
    #[serde(skip_serializing_if = "Objective::is_energy")]
    pub objective: Objective,
    /// Points of the energy–cycle-time curve stored with the result, in 0..=50; 0
    /// (default) stores none.
    #[serde(skip_serializing_if = "is_zero")]
    #[cfg_attr(feature = "service", schema(minimum = 0, maximum = 50))]
    pub pareto_points: u32,
    /// What the job gets when `time_budget_s` runs out before its searches end: `truncate`
    /// (default) the best plan found within the budget — the benchmark's where that is
    /// better — marked `truncated` on the job and the plan; `fail`: no plan, the job fails
    /// with `time-budget-exceeded`.
    #[serde(skip_serializing_if = "OnTimeBudget::is_truncate")]
    pub on_time_budget: OnTimeBudget,
    /// The order of the tasks: `given` (default) — the document's — or `optimize`: the
    /// order of least energy (of the shortest cycle under `objective` `time`) that keeps
    /// every `tasks[i].after`.
    #[serde(skip_serializing_if = "TaskOrder::is_given")]
    pub order: TaskOrder,
    /// How a plan without `cycle_time_s` chooses its segments' durations (objective
    /// `energy`): `allocated` (default) — the cycle time of the thesis' rule, every move at
    /// `a_max_m_s2`, spent where it saves the most energy, as for a takt time of that
    /// length; `rule` — every segment at the rule's duration, as the thesis plans.
    #[serde(skip_serializing_if = "Durations::is_allocated")]
    pub durations: Durations,
}

fn is_zero(x: &u32) -> bool {
    *x == 0
}

impl Default for PlannerOptionsDoc {
    fn default() -> Self {
        PlannerOptionsDoc {
            kind: PlannerKind::Optimized,
            seed: 0,
            initial: InitialSolution::Fixed,
            time_budget_s: 60.0,
            a_max_m_s2: 3.0,
            samples_per_segment: 101,
            singularity_margin: 0.01,
            tipping_margin_n: 20.0,
            clearance_m: DEFAULT_CLEARANCE_M,
            benchmark_safe_distance_m: None,
            max_iterations: 400,
            speed_shaping: true,
            stage1_cost: None,
            cycle_time_s: None,
            objective: Objective::Energy,
            on_time_budget: OnTimeBudget::Truncate,
            pareto_points: 0,
            order: TaskOrder::Given,
            durations: Durations::Allocated,
        }
    }
}

/// Default of `planner.clearance_m` [m] (see the field).
pub const DEFAULT_CLEARANCE_M: f64 = 0.02;

fn default_wall_thickness_m() -> f64 {
    DEFAULT_WALL_THICKNESS_M
}

fn default_approach_distance_m() -> f64 {
    DEFAULT_APPROACH_DISTANCE_M
}

impl Default for PlannerOptions {
    /// The documented defaults of [`PlannerOptionsDoc`].
    fn default() -> Self {
        PlannerOptions::try_from(PlannerOptionsDoc::default())
            .expect("the default planner options are valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omitted_fields_take_their_documented_defaults() {
        let doc: JobDocument = serde_json::from_str(
            r#"{"workspace": {"x_min_m": -3, "x_max_m": 3, "y_min_m": -1, "y_max_m": 5,
                              "wall_height_m": 0.5},
                "start": {"x_m": 0, "y_m": 0, "theta_rad": 0},
                "tasks": [{"position_m": [0, 5.05, 0.7], "heading_rad": 1.5}]}"#,
        )
        .unwrap();
        assert_eq!(doc.workspace.wall_thickness_m, 0.1);
        assert!(doc.obstacles.is_empty());
        assert_eq!(doc.tasks[0].approach_distance_m, 0.1);
        assert_eq!(doc.robot, None);
        assert_eq!(doc.planner, PlannerOptionsDoc::default());
        assert_eq!(doc.planner.kind, PlannerKind::Optimized);
        assert_eq!(doc.obstacles.first().map(|o| o.yaw_rad), None);
    }

    #[test]
    fn unknown_fields_are_rejected_at_every_level() {
        for bad in [
            r#"{"workspace": {"x_min_m": -3, "x_max_m": 3, "y_min_m": -1, "y_max_m": 5,
                "wall_height_m": 0.5, "colour": 1}, "start": {"x_m": 0, "y_m": 0, "theta_rad": 0},
                "tasks": []}"#,
            r#"{"workspace": {"x_min_m": -3, "x_max_m": 3, "y_min_m": -1, "y_max_m": 5,
                "wall_height_m": 0.5}, "start": {"x_m": 0, "y_m": 0, "theta_rad": 0},
                "tasks": [], "planner": {"seeed": 1}}"#,
            r#"{"workspace": {"x_min_m": -3, "x_max_m": 3, "y_min_m": -1, "y_max_m": 5,
                "wall_height_m": 0.5}, "start": {"x_m": 0, "y_m": 0, "theta_rad": 0},
                "tasks": [], "extra": true}"#,
        ] {
            assert!(serde_json::from_str::<JobDocument>(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_document_round_trips_through_json() {
        let doc = JobDocument {
            workspace: WorkspaceDoc {
                x_min_m: -3.0,
                x_max_m: 3.0,
                y_min_m: -1.0,
                y_max_m: 5.0,
                wall_height_m: 0.5,
                wall_thickness_m: 0.1,
            },
            obstacles: vec![ObstacleDoc {
                center_m: [-1.0, 4.5],
                size_m: [0.1, 0.1, 0.2],
                yaw_rad: 0.3,
            }],
            start: StartDoc {
                x_m: -2.25,
                y_m: 3.0,
                theta_rad: std::f64::consts::FRAC_PI_2,
            },
            tasks: vec![TaskDoc {
                position_m: [-2.0, 5.05, 0.7],
                heading_rad: std::f64::consts::FRAC_PI_2,
                approach_distance_m: 0.1,
                after: vec![],
            }],
            end: Some(EndDoc {
                x_m: -2.0,
                y_m: 3.0,
                theta_rad: 0.0,
            }),
            robot: Some(RobotSpec::vincitech()),
            planner: PlannerOptionsDoc {
                kind: PlannerKind::Benchmark,
                benchmark_safe_distance_m: Some(0.8),
                order: TaskOrder::Optimize,
                ..Default::default()
            },
        };
        let json = serde_json::to_string(&doc).unwrap();
        let back: JobDocument = serde_json::from_str(&json).unwrap();
        assert_eq!(back, doc);
    }
}
