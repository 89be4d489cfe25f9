//! Validated job types. Their fields are private to the `job` module and only the
//! validation in `validate.rs` builds them, so a value of these types always satisfies the
//! rules listed there (finite numbers, ordered bounds, reachable tasks, ...).

use crate::collision::{CollisionWorld, FloorBox, Walls};
use crate::math::Pose;
use crate::robot::RobotModel;
use nalgebra::{Matrix3, Rotation3, Translation3, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The collision world of `workspace`'s walls and `obstacles`.
/// How far below its distance at the start pose a job's required clearance is set when the
/// robot starts closer to the world than `planner.clearance_m` [m].
pub const START_CLEARANCE_SLACK_M: f64 = 0.001;

/// Distance [m] of the platform and the resting arm at `start` from the walls and obstacles
/// (capped at 1 m).
pub(super) fn start_clearance_m(
    workspace: &Workspace,
    obstacles: &[BoxObstacle],
    robot: &RobotModel,
    start: &Vector3<f64>,
) -> f64 {
    let world = collision_world(workspace, obstacles);
    let mut data = robot.create_data();
    crate::kinematics::forward_kinematics(robot, &mut data, start, &robot.q_rest);
    world.robot_clearances(robot, &data, 1.0).0.distance_m
}

pub fn collision_world(workspace: &Workspace, obstacles: &[BoxObstacle]) -> CollisionWorld {
    CollisionWorld::new(
        &workspace.walls(),
        obstacles.iter().map(BoxObstacle::floor_box),
    )
}

/// Which planner runs the job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum PlannerKind {
    /// The fixed waypoint method of VinciTech (5.1).
    Benchmark,
    /// The two-stage optimization of Chapter 4.
    Optimized,
}

/// The initial solution of the optimizer (5.4, Table 5.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "lowercase")]
pub enum InitialSolution {
    /// Fixed mid-range optimization variables.
    Fixed,
    /// Uniformly random optimization variables drawn from the job seed.
    Random,
}

/// What a plan minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The energy drawn from the battery (4.32)–(4.42), within `cycle_time_s` when given.
    #[default]
    Energy,
    /// The cycle time, on the paths the planner chooses.
    Time,
}

impl Objective {
    pub fn is_energy(&self) -> bool {
        *self == Objective::Energy
    }
}

/// What a job gets when `planner.time_budget_s` runs out before its searches end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum OnTimeBudget {
    /// The best plan found within the budget (the benchmark's where that is better), marked
    /// `truncated`.
    #[default]
    Truncate,
    /// No plan: the job fails with `time-budget-exceeded`.
    Fail,
}

impl OnTimeBudget {
    pub fn is_truncate(&self) -> bool {
        *self == OnTimeBudget::Truncate
    }
}

/// In which order a plan serves the tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum TaskOrder {
    /// The document's order.
    #[default]
    Given,
    /// The order the planner chooses: least energy (the shortest cycle under
    /// `objective: "time"`), keeping every `tasks[i].after`.
    Optimize,
}

impl TaskOrder {
    pub fn is_given(&self) -> bool {
        *self == TaskOrder::Given
    }
}

/// How a plan without a takt time (`cycle_time_s`) chooses the durations of its segments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Durations {
    /// The cycle time of the thesis' rule (every move at `a_max_m_s2`), spent where it saves
    /// the most energy: the plan of a takt time of that length.
    #[default]
    Allocated,
    /// Every segment at the rule's duration, as the thesis plans.
    Rule,
}

impl Durations {
    pub fn is_allocated(&self) -> bool {
        *self == Durations::Allocated
    }
}

/// What stage 1 minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Stage1Cost {
    /// Centre plus wheel path length (4.17), as in the thesis.
    #[default]
    PathLength,
    /// Estimated energy: each platform path and each arm move to and from the task start
    /// with the thesis' initial time law, from the Newton–Euler model (the thesis' 6.2
    /// suggestion of optimizing the stops for energy with the arm's initial solution).
    Energy,
}

/// The walled rectangle `[x_min, x_max] × [y_min, y_max]` the platform must stay in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    pub(super) x_min_m: f64,
    pub(super) x_max_m: f64,
    pub(super) y_min_m: f64,
    pub(super) y_max_m: f64,
    pub(super) wall_height_m: f64,
    pub(super) wall_thickness_m: f64,
}

impl Workspace {
    pub fn x_min_m(&self) -> f64 {
        self.x_min_m
    }
    pub fn x_max_m(&self) -> f64 {
        self.x_max_m
    }
    pub fn y_min_m(&self) -> f64 {
        self.y_min_m
    }
    pub fn y_max_m(&self) -> f64 {
        self.y_max_m
    }
    pub fn wall_height_m(&self) -> f64 {
        self.wall_height_m
    }
    pub fn wall_thickness_m(&self) -> f64 {
        self.wall_thickness_m
    }
    /// Extent along x [m].
    pub fn width_x_m(&self) -> f64 {
        self.x_max_m - self.x_min_m
    }
    /// Extent along y [m].
    pub fn depth_y_m(&self) -> f64 {
        self.y_max_m - self.y_min_m
    }
    /// Whether the floor point (x, y) lies in the closed rectangle.
    pub fn contains_xy(&self, x_m: f64, y_m: f64) -> bool {
        (self.x_min_m..=self.x_max_m).contains(&x_m) && (self.y_min_m..=self.y_max_m).contains(&y_m)
    }
    /// The edge a task with horizontal approach direction `direction` lies behind: its
    /// outward unit normal and its coordinate along that normal (the edge whose normal is
    /// most aligned with the direction).
    pub fn edge_facing(&self, direction: &Vector2<f64>) -> (Vector2<f64>, f64) {
        let edges = [
            (Vector2::new(1.0, 0.0), self.x_max_m),
            (Vector2::new(-1.0, 0.0), -self.x_min_m),
            (Vector2::new(0.0, 1.0), self.y_max_m),
            (Vector2::new(0.0, -1.0), -self.y_min_m),
        ];
        edges
            .into_iter()
            .max_by(|a, b| a.0.dot(direction).total_cmp(&b.0.dot(direction)))
            .expect("four edges")
    }
    /// The walls standing around the workspace.
    pub fn walls(&self) -> Walls {
        Walls {
            x_min_m: self.x_min_m,
            x_max_m: self.x_max_m,
            y_min_m: self.y_min_m,
            y_max_m: self.y_max_m,
            height_m: self.wall_height_m,
            thickness_m: self.wall_thickness_m,
        }
    }
    /// How far (x, y) lies outside the rectangle [m]; 0 inside.
    pub fn distance_outside_xy_m(&self, x_m: f64, y_m: f64) -> f64 {
        let dx = (self.x_min_m - x_m).max(x_m - self.x_max_m).max(0.0);
        let dy = (self.y_min_m - y_m).max(y_m - self.y_max_m).max(0.0);
        dx.hypot(dy)
    }
}

/// A box standing on the floor, rotated by `yaw_rad` about the vertical through its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxObstacle {
    pub(super) center_xy_m: Vector2<f64>,
    pub(super) size_m: Vector3<f64>,
    pub(super) yaw_rad: f64,
}

impl BoxObstacle {
    /// Centre of the footprint in the world [m].
    pub fn center_xy_m(&self) -> Vector2<f64> {
        self.center_xy_m
    }
    /// Full size along the box axes `[x, y, z]` [m]; z is the height.
    pub fn size_m(&self) -> Vector3<f64> {
        self.size_m
    }
    pub fn yaw_rad(&self) -> f64 {
        self.yaw_rad
    }
    pub fn half_extents_m(&self) -> Vector3<f64> {
        self.size_m * 0.5
    }
    /// The box as collision geometry.
    pub fn floor_box(&self) -> FloorBox {
        FloorBox {
            world_from_box: self.world_from_box(),
            half_extents_m: self.half_extents_m(),
        }
    }
    /// Pose of the box centre (half its height above the floor) in the world.
    pub fn world_from_box(&self) -> Pose {
        Pose::from_parts(
            Translation3::new(self.center_xy_m.x, self.center_xy_m.y, 0.5 * self.size_m.z),
            crate::math::rot_z(self.yaw_rad),
        )
    }
}

/// One task motion (4.1)–(4.2): the tool tip starts `approach_distance_m` in front of
/// `position_m`, moves along the horizontal approach direction to it, and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    pub(super) position_m: Vector3<f64>,
    pub(super) heading_rad: f64,
    pub(super) approach_distance_m: f64,
}

impl Task {
    /// The task at `(0, 0, height_m)` approached along +x over `approach_distance_m`: the
    /// frame in which the arm's reachability is tabulated.
    pub fn reference(height_m: f64, approach_distance_m: f64) -> Task {
        Task {
            position_m: Vector3::new(0.0, 0.0, height_m),
            heading_rad: 0.0,
            approach_distance_m,
        }
    }

    /// r_task in the world [m].
    pub fn position_m(&self) -> Vector3<f64> {
        self.position_m
    }
    /// θ_task [rad].
    pub fn heading_rad(&self) -> f64 {
        self.heading_rad
    }
    /// d_task of (4.1) [m].
    pub fn approach_distance_m(&self) -> f64 {
        self.approach_distance_m
    }
    /// The horizontal unit approach direction `(cos θ_task, sin θ_task, 0)` (Figure 4.1).
    pub fn approach_direction(&self) -> Vector3<f64> {
        let (s, c) = self.heading_rad.sin_cos();
        Vector3::new(c, s, 0.0)
    }
    /// r_S of (4.1): `r_task − d_task · (cos θ, sin θ, 0)` [m].
    pub fn start_point_m(&self) -> Vector3<f64> {
        self.position_m - self.approach_distance_m * self.approach_direction()
    }
    /// The tool pose with its tip at `point_m` and its z axis along the approach direction:
    /// ZYZ angles ψ = [θ_task, π/2, 0] (4.1 with NOTES 4), i.e. `R = Rz(θ) · Ry(π/2)`.
    /// The matrix is written out so that it is exact: tool x = −world z, tool y =
    /// (−sin θ, cos θ, 0), tool z = (cos θ, sin θ, 0).
    pub fn world_from_tool_at(&self, point_m: &Vector3<f64>) -> Pose {
        let (s, c) = self.heading_rad.sin_cos();
        let r = Matrix3::new(0.0, -s, c, 0.0, c, s, -1.0, 0.0, 0.0);
        Pose::from_parts(
            Translation3::from(*point_m),
            Rotation3::from_matrix_unchecked(r),
        )
    }
    /// Tool pose at the start of the task motion, q_S of (4.1).
    pub fn world_from_tool_start(&self) -> Pose {
        self.world_from_tool_at(&self.start_point_m())
    }
    /// Tool pose at the task position, q_F of (4.2).
    pub fn world_from_tool_final(&self) -> Pose {
        self.world_from_tool_at(&self.position_m)
    }
    /// Wrist centre with the tip at `point_m`: `point − L_m,4 · approach direction`
    /// (3.21, 4.4 with NOTES 6) [m].
    pub fn wrist_center_at_m(&self, point_m: &Vector3<f64>, tool_length_m: f64) -> Vector3<f64> {
        point_m - tool_length_m * self.approach_direction()
    }
}

/// Planner options with every default resolved and every range checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOptions {
    pub(super) kind: PlannerKind,
    pub(super) seed: u64,
    pub(super) initial: InitialSolution,
    pub(super) time_budget_s: f64,
    pub(super) a_max_m_s2: f64,
    pub(super) samples_per_segment: usize,
    pub(super) singularity_margin: f64,
    pub(super) tipping_margin_n: f64,
    pub(super) clearance_m: f64,
    pub(super) benchmark_safe_distance_m: Option<f64>,
    pub(super) max_iterations: u32,
    pub(super) speed_shaping: bool,
    pub(super) stage1_cost: Stage1Cost,
    pub(super) cycle_time_s: Option<f64>,
    pub(super) objective: Objective,
    pub(super) on_time_budget: OnTimeBudget,
    pub(super) pareto_points: u32,
    pub(super) order: TaskOrder,
    pub(super) durations: Durations,
}

impl PlannerOptions {
    pub fn kind(&self) -> PlannerKind {
        self.kind
    }
    pub fn seed(&self) -> u64 {
        self.seed
    }
    pub fn initial(&self) -> InitialSolution {
        self.initial
    }
    /// Time budget [s], in (0, [`super::MAX_TIME_BUDGET_S`]]: a safety cap on the job's
    /// cost, measured on the clock the caller plans with (the CPU time of the job's pool).
    pub fn time_budget_s(&self) -> f64 {
        self.time_budget_s
    }
    /// a_max of (4.29) [m/s²], > 0.
    pub fn a_max_m_s2(&self) -> f64 {
        self.a_max_m_s2
    }
    /// Samples per trajectory segment, in [`super::SAMPLES_PER_SEGMENT`].
    pub fn samples_per_segment(&self) -> usize {
        self.samples_per_segment
    }
    /// Smallest admissible singular value of the arm Jacobian, in [0, 1].
    pub fn singularity_margin(&self) -> f64 {
        self.singularity_margin
    }
    /// Smallest admissible wheel normal force [N], ≥ 0.
    pub fn tipping_margin_n(&self) -> f64 {
        self.tipping_margin_n
    }

    /// Smallest admissible robot–world distance over continuous time [m].
    pub fn clearance_m(&self) -> f64 {
        self.clearance_m
    }
    /// The benchmark's safe distance from the workspace edge [m]; `None`: planner chooses.
    pub fn benchmark_safe_distance_m(&self) -> Option<f64> {
        self.benchmark_safe_distance_m
    }
    /// Iteration cap n_max, in [`super::MAX_ITERATIONS`].
    pub fn max_iterations(&self) -> u32 {
        self.max_iterations
    }
    /// What stage 1 minimises.
    pub fn stage1_cost(&self) -> Stage1Cost {
        self.stage1_cost
    }
    /// Whether stage 2 may reshape speed profiles (the quintic term c).
    pub fn speed_shaping(&self) -> bool {
        self.speed_shaping
    }
    /// The takt time the plan's duration must keep [s], if any.
    pub fn cycle_time_s(&self) -> Option<f64> {
        self.cycle_time_s
    }
    /// What the plan minimises.
    pub fn objective(&self) -> Objective {
        self.objective
    }
    /// What the job gets when its time budget runs out.
    pub fn on_time_budget(&self) -> OnTimeBudget {
        self.on_time_budget
    }
    /// Points of the energy–cycle-time curve to store with the result (0: none).
    pub fn pareto_points(&self) -> u32 {
        self.pareto_points
    }
    /// Whether the tasks are served in the document's order or in the planner's.
    pub fn order(&self) -> TaskOrder {
        self.order
    }
    /// How a plan without a takt time chooses its segments' durations.
    pub fn durations(&self) -> Durations {
        self.durations
    }
    /// The takt time the durations are allocated within: `cycle_time_s`, or, for an energy
    /// plan with allocated durations, `rule_cycle_s` (the cycle of the rule's durations);
    /// `None`: every segment keeps its duration.
    pub fn allocation_cycle_s(&self, rule_cycle_s: f64) -> Option<f64> {
        match (self.cycle_time_s, self.objective, self.durations) {
            (Some(takt), _, _) => Some(takt),
            (None, Objective::Energy, Durations::Allocated) => Some(rule_cycle_s),
            (None, _, _) => None,
        }
    }

    // Options every value of which is valid, so that they can be set without validation.

    /// The same options with planner `kind`.
    pub fn with_kind(mut self, kind: PlannerKind) -> Self {
        self.kind = kind;
        self
    }
    /// The same options with `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// The same options with the initial solution `initial`.
    pub fn with_initial(mut self, initial: InitialSolution) -> Self {
        self.initial = initial;
        self
    }
    /// The same options with speed shaping on or off.
    pub fn with_speed_shaping(mut self, speed_shaping: bool) -> Self {
        self.speed_shaping = speed_shaping;
        self
    }
    /// The same options with stage-1 cost `cost`.
    pub fn with_stage1_cost(mut self, cost: Stage1Cost) -> Self {
        self.stage1_cost = cost;
        self
    }
    /// The same options with the task order `order`.
    pub fn with_order(mut self, order: TaskOrder) -> Self {
        self.order = order;
        self
    }
    /// The same options with the durations chosen by `durations`.
    pub fn with_durations(mut self, durations: Durations) -> Self {
        self.durations = durations;
        self
    }
}

/// A validated job: everything a planner needs, in SI units and the world frame.
#[derive(Debug, Clone)]
pub struct Job {
    pub(super) workspace: Workspace,
    pub(super) obstacles: Vec<BoxObstacle>,
    pub(super) start_platform: Vector3<f64>,
    pub(super) tasks: Vec<Task>,
    /// `tasks[i].after`, validated.
    pub(super) precedence: super::Precedence,
    /// Platform pose `[x m, y m, θ rad]` the plan must end at, the arm at rest.
    pub(super) end_platform: Option<Vector3<f64>>,
    pub(super) robot: Arc<RobotModel>,
    pub(super) planner: PlannerOptions,
    /// Distance of the robot, arm at rest, at the start pose from the walls and obstacles
    /// [m] (see [`Job::required_clearance_m`]).
    pub(super) start_clearance_m: f64,
}

impl Job {
    pub fn workspace(&self) -> &Workspace {
        &self.workspace
    }
    pub fn obstacles(&self) -> &[BoxObstacle] {
        &self.obstacles
    }
    /// Platform pose `[x m, y m, θ rad]` at the start.
    pub fn start_platform(&self) -> Vector3<f64> {
        self.start_platform
    }
    /// The tasks, in the document's order; never empty. The planners serve them in this
    /// order (see [`Job::in_order`]).
    pub fn tasks(&self) -> &[Task] {
        &self.tasks
    }
    /// Which tasks each task must follow (document indices).
    pub fn precedence(&self) -> &super::Precedence {
        &self.precedence
    }
    /// Platform pose `[x m, y m, θ rad]` the plan must end at, the arm at rest; `None`: the
    /// plan ends where its last task leaves the platform.
    pub fn end_platform(&self) -> Option<Vector3<f64>> {
        self.end_platform
    }
    /// The job a planner serves to visit this job's tasks in `order` (document indices, a
    /// permutation of them): its `tasks()[k]` is this job's `tasks()[order[k]]`, without
    /// precedence and with `planner.order` given. Planners label what they produce by the
    /// index in the job they are given; map it back through `order`.
    ///
    /// # Panics
    /// When `order` is not a permutation of the task indices.
    pub fn in_order(&self, order: &[usize]) -> Job {
        let mut seen = vec![false; self.tasks.len()];
        for &i in order {
            assert!(!std::mem::replace(&mut seen[i], true), "task {i} twice");
        }
        assert_eq!(order.len(), self.tasks.len(), "every task once");
        Job {
            tasks: order.iter().map(|&i| self.tasks[i]).collect(),
            precedence: super::Precedence::none(order.len()),
            planner: self.planner.with_order(TaskOrder::Given),
            ..self.clone()
        }
    }
    pub fn robot(&self) -> &Arc<RobotModel> {
        &self.robot
    }
    pub fn planner(&self) -> &PlannerOptions {
        &self.planner
    }
    /// The collision world of the job: its walls and obstacles.
    pub fn collision_world(&self) -> CollisionWorld {
        collision_world(&self.workspace, &self.obstacles)
    }

    /// The clearance every plan of the job keeps over continuous time [m]:
    /// `planner.clearance_m`, or, where the robot already stands closer to the walls or
    /// obstacles at its start pose, that distance less [`START_CLEARANCE_SLACK_M`] (a bound
    /// certified over an interval that starts at the start pose stays just below the
    /// distance there) — a plan never brings the robot closer to the world than the
    /// clearance or than it starts.
    pub fn required_clearance_m(&self) -> f64 {
        self.planner
            .clearance_m()
            .min(self.start_clearance_m - START_CLEARANCE_SLACK_M)
    }
    /// The same job with other (independently validated) planner options.
    ///
    /// Fails when `benchmark_safe_distance_m` does not fit this job's workspace.
    pub fn with_planner(
        mut self,
        planner: PlannerOptions,
    ) -> Result<Job, crate::validation::ValidationErrors> {
        let mut v = crate::validation::Validator::new();
        check_safe_distance(&mut v, &planner, &self.workspace);
        self.planner = planner;
        v.finish(self)
    }
}

/// The benchmark's safe line must lie inside the workspace: at most half its smaller extent.
pub(super) fn check_safe_distance(
    v: &mut crate::validation::Validator,
    p: &PlannerOptions,
    ws: &Workspace,
) {
    if let Some(s) = p.benchmark_safe_distance_m {
        let half = 0.5 * ws.width_x_m().min(ws.depth_y_m());
        v.check(
            s <= half,
            "planner.benchmark_safe_distance_m",
            format!("must be at most half the smaller workspace extent ({half} m)"),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_from_zyz;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    fn task(heading_rad: f64) -> Task {
        Task {
            position_m: Vector3::new(1.0, 2.0, 0.7),
            heading_rad,
            approach_distance_m: 0.1,
        }
    }

    #[test]
    fn the_tool_z_axis_points_along_the_approach_direction() {
        for heading in [0.0, FRAC_PI_2, 2.5, -1.0] {
            let t = task(heading);
            let pose = t.world_from_tool_at(&t.position_m());
            // Independent construction: ZYZ angles [θ, π/2, 0] (NOTES 4).
            let expected = rotation_from_zyz(&Vector3::new(heading, FRAC_PI_2, 0.0));
            assert_relative_eq!(pose.rotation.matrix(), expected.matrix(), epsilon = 1e-15);
            assert_relative_eq!(
                pose.rotation * Vector3::z(),
                t.approach_direction(),
                epsilon = 1e-15
            );
            assert_relative_eq!(pose.rotation.matrix().determinant(), 1.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn the_start_point_lies_d_task_behind_the_task_along_the_approach() {
        // (4.1): r_S = r_task − Rz(θ) [d, 0, 0]ᵀ; θ = π/2 moves it back along −y.
        let t = task(FRAC_PI_2);
        assert_relative_eq!(
            t.start_point_m(),
            Vector3::new(1.0, 1.9, 0.7),
            epsilon = 1e-15
        );
        let (s, c) = 0.4f64.sin_cos();
        assert_relative_eq!(
            task(0.4).start_point_m(),
            Vector3::new(1.0 - 0.1 * c, 2.0 - 0.1 * s, 0.7),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            t.wrist_center_at_m(&t.position_m(), 0.2),
            Vector3::new(1.0, 1.8, 0.7),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            t.world_from_tool_start().translation.vector,
            t.start_point_m()
        );
    }

    #[test]
    fn a_yawed_box_is_placed_half_its_height_above_the_floor() {
        let b = BoxObstacle {
            center_xy_m: Vector2::new(1.0, 4.5),
            size_m: Vector3::new(0.1, 0.3, 0.2),
            yaw_rad: FRAC_PI_2,
        };
        let pose = b.world_from_box();
        assert_relative_eq!(pose.translation.vector, Vector3::new(1.0, 4.5, 0.1));
        assert_relative_eq!(pose.rotation * Vector3::x(), Vector3::y(), epsilon = 1e-15);
    }

    #[test]
    fn workspace_containment_is_closed_and_distances_are_euclidean() {
        let w = Workspace {
            x_min_m: -3.0,
            x_max_m: 3.0,
            y_min_m: -1.0,
            y_max_m: 5.0,
            wall_height_m: 0.5,
            wall_thickness_m: 0.1,
        };
        assert!(w.contains_xy(3.0, -1.0));
        assert!(!w.contains_xy(3.0 + 1e-12, 0.0));
        assert_eq!(w.distance_outside_xy_m(0.0, 0.0), 0.0);
        assert_relative_eq!(w.distance_outside_xy_m(6.0, 9.0), 5.0);
    }
}
