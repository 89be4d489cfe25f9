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
//!
//! The thesis' room is empty; in a plant layout the rule is kept wherever it works and
//! bent only where it does not:
//! * **Routing.** A straight platform move that would meet a wall or an obstacle (platform
//!   box, or the arm at rest) is replaced by the shortest collision-free route with
//!   [`BenchmarkRules::clearance_m`] around the footprint ([`super::route`]), driven as a
//!   chain of straight rest-to-rest moves. A safe-line point that is itself blocked is left
//!   out: the platform is routed straight to the stop and does not back out afterwards.
//!   Every straight move keeps the clearance (relaxed near a tight stop it leaves or enters,
//!   see [`Router::straight_keeps_clearance`]); routes keep [`super::ROUTE_MARGIN_M`] more
//!   where the room allows.
//! * **Other stops.** When the rule's stop is infeasible (the robot at rest within the
//!   clearance of the world at the stop, no IK branch that follows the task line, an arm move
//!   that collides, leaves the limits or tips, or no route to the stop), the stops at the
//!   reach fractions [`REACH_FRACTIONS`] and heading offsets [`HEADING_OFFSETS_RAD`] are tried
//!   in that order (offsets outer), then up to [`MAP_STOPS`] verified stops of the
//!   reachability map ([`super::map_stops`]), the nearest to the rule's stop first; the first
//!   feasible one is taken. The map's stops serve tasks the aligned stops cannot: next to a
//!   room corner, or where the arm base on the approach line brings the wrist within the
//!   singularity margin.

use super::assemble::assemble_plan;
use super::check::segment::check_segment;
use super::error::PlanError;
use super::plan::Plan;
use super::reach::maps::ReachMaps;
use super::reach::stop_search::map_stops;
use super::reach::stops::{TaskConfiguration, TaskMargins, arm_segments_for, task_configurations};
use super::route::router::Router;
use crate::collision::{Clearance, CollisionWorld};
use crate::job::{Job, PlannerKind, Task};
use crate::kinematics::forward_kinematics;
use crate::math::wrap_pi;
use crate::robot::{RobotData, RobotModel};
use crate::trajectory::{
    QuarticPath, Segment, SegmentKind, SegmentMotion, TimeLaw, platform_move_duration_s,
};
use nalgebra::Vector3;

/// Reach fractions κ tried for a stop, nearest to the thesis' 0.6 first.
pub const REACH_FRACTIONS: [f64; 7] = [0.6, 0.5, 0.7, 0.4, 0.8, 0.3, 0.9];
/// Offsets of the platform heading from the task heading tried for a stop [rad], the
/// thesis' alignment first; the arm base stays on the approach line.
pub const HEADING_OFFSETS_RAD: [f64; 5] = [0.0, 0.1, -0.1, 0.2, -0.2];
/// Stops of the reachability map tried for a task none of the aligned stops serves.
pub const MAP_STOPS: usize = 16;
/// Weight of a heading difference against a distance when the map's stops are ordered by
/// their nearness to the rule's stop [m/rad].
const HEADING_WEIGHT_M_PER_RAD: f64 = 0.5;

/// The benchmark's free numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchmarkRules {
    /// Distance of the platform centre from the task's wall on the safe line [m].
    pub safe_distance_m: f64,
    /// Fraction κ of the horizontal reach d_m (4.3) between the shoulder and the wrist at
    /// the task point.
    pub reach_fraction: f64,
    /// PoseCheck around the footprint of a move routed around walls and obstacles [m].
    pub clearance_m: f64,
}

impl Default for BenchmarkRules {
    fn default() -> Self {
        BenchmarkRules {
            safe_distance_m: 1.2,
            reach_fraction: 0.6,
            clearance_m: 0.02,
        }
    }
}

/// The platform pose at a task's stop: facing the task, arm base on the approach line.
pub fn benchmark_stop(model: &RobotModel, task: &Task, rules: &BenchmarkRules) -> Vector3<f64> {
    stop_at(model, task, rules.reach_fraction, 0.0)
}

/// The stop with the arm base `L_m,4 + κ · d_m` behind the task on the approach line and
/// the platform heading `θ_task + heading_offset`.
fn stop_at(model: &RobotModel, task: &Task, kappa: f64, heading_offset: f64) -> Vector3<f64> {
    let theta = task.heading_rad() + heading_offset;
    let dir = task.approach_direction();
    let shoulder_z = model.arm_base_height_m() + model.dh[0].d_m;
    let reach = model.dh[1].a_m + model.dh[3].d_m;
    let dz = task.position_m().z - shoulder_z;
    let d_m = (reach * reach - dz * dz).max(0.0).sqrt(); // (4.3), NOTES 6
    let base = task.position_m() - dir * (model.tool_length_m() + kappa * d_m);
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
        time_law: TimeLaw::for_limits(&model.limits, tf, 0.0),
    })
}

/// What the benchmark plans with: the job, its world and the scratch of the checks.
struct Context<'a> {
    job: &'a Job,
    world: &'a CollisionWorld,
    rules: &'a BenchmarkRules,
    data: RobotData,
    /// Routes with the clearance, and with [`super::ROUTE_MARGIN_M`] more.
    router: Router<'a>,
    wide: Router<'a>,
}

/// One task's visit: the moves to the stop, the four arm segments, the moves back out.
struct Visit {
    segments: Vec<Segment>,
    /// Where the platform waits for the next task.
    end: Vector3<f64>,
}

impl Context<'_> {
    fn model(&self) -> &RobotModel {
        self.job.robot().as_ref()
    }

    /// Distance of the robot at `pose` with the arm at rest from the world (and of the arm
    /// from its platform), as the plan's certificate measures it.
    fn rest_clearance(&mut self, pose: &Vector3<f64>) -> Clearance {
        let model = self.job.robot().as_ref();
        forward_kinematics(model, &mut self.data, pose, &model.q_rest);
        self.world
            .robot_clearance(model, &self.data, self.rules.clearance_m + 0.1)
    }

    /// Why the robot at rest at the stop `pose` is too close to the world, if it is.
    fn stop_blocked(&mut self, pose: &Vector3<f64>) -> Option<String> {
        let c = self.rest_clearance(pose);
        if c.distance_m >= self.rules.clearance_m {
            return None;
        }
        let model = self.model();
        Some(match c.hit {
            Some(hit) if c.distance_m < 0.0 => {
                format!(
                    "{} at the stop by {:.3} m",
                    hit.describe(model),
                    -c.distance_m
                )
            }
            Some(hit) => format!(
                "{} at the stop within {:.3} m of {} (the clearance asks {:.3} m)",
                hit.part_name(model),
                c.distance_m,
                hit.object,
                self.rules.clearance_m
            ),
            None => format!("the robot at the stop within {:.3} m", c.distance_m),
        })
    }

    /// The poses of a collision-free platform move `from → to`: the straight move when it
    /// keeps the clearance, else the route around what is in the way.
    fn moves(
        &mut self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
    ) -> Result<Vec<Vector3<f64>>, String> {
        if self.router.straight_keeps_clearance(from, to) {
            return Ok(vec![*from, *to]);
        }
        let wide = self.wide.route(from, to);
        wide.or_else(|| self.router.route(from, to)).ok_or_else(|| {
            format!(
                "no collision-free platform route from ({:.2}, {:.2}) to ({:.2}, {:.2})",
                from.x, from.y, to.x, to.y
            )
        })
    }

    /// Platform segments through `poses`.
    fn platform_segments(&self, task: usize, poses: &[Vector3<f64>]) -> Vec<Segment> {
        let a_max = self.job.planner().a_max_m_s2();
        poses
            .windows(2)
            .filter_map(|w| platform_segment(self.model(), task, w[0], w[1], a_max))
            .collect()
    }

    /// The arm segments of task `i` at `stop`, each arm move checked for collisions, joint
    /// limits and tipping: in the IK branch nearest to the rest pose whose task line is
    /// feasible, else in the next such branch whose arm moves are; or why none is (the
    /// nearest branch's reason).
    fn arm_segments(&mut self, i: usize, stop: &Vector3<f64>) -> Result<[Segment; 4], String> {
        // The other branches' task lines are checked only where the nearest one fails.
        let nearest = self.configurations(i, stop, 1)?[0];
        let reason = match self.arm_in(i, stop, &nearest) {
            Ok(arm) => return Ok(arm),
            Err(reason) => reason,
        };
        let others = self.configurations(i, stop, usize::MAX).unwrap_or_default();
        for config in others.iter().skip(1) {
            if let Ok(arm) = self.arm_in(i, stop, config) {
                return Ok(arm);
            }
        }
        Err(reason)
    }

    /// Up to `max` configurations of task `i` at `stop` whose task line is feasible, nearest
    /// to the rest pose first.
    fn configurations(
        &mut self,
        i: usize,
        stop: &Vector3<f64>,
        max: usize,
    ) -> Result<Vec<TaskConfiguration>, String> {
        let model = self.job.robot().as_ref();
        task_configurations(
            model,
            &mut self.data,
            stop,
            &self.job.tasks()[i],
            &TaskMargins::of(self.job),
            Some(self.world),
            &model.q_rest,
            max,
        )
        .map_err(|e| format!("tasks[{i}]: {e}"))
    }

    /// The arm segments of task `i` at `stop` in `config`, when its arm moves are feasible.
    fn arm_in(
        &mut self,
        i: usize,
        stop: &Vector3<f64>,
        config: &TaskConfiguration,
    ) -> Result<[Segment; 4], String> {
        let arm = arm_segments_for(self.job, i, stop, config).map_err(|e| match e {
            PlanError::Task { reason, .. } => reason,
            other => other.to_string(),
        })?;
        self.arm_moves_feasible(arm)
    }

    /// `arm` when its arm moves keep the clearance, the joint limits and the tipping margin.
    /// The robot's motion limits do not decide: every segment is stretched to them
    /// afterwards ([`super::stretch_all`]), so that a stop is not chosen by how near its
    /// sampled peaks come to a limit at the rule's duration.
    fn arm_moves_feasible(&mut self, arm: [Segment; 4]) -> Result<[Segment; 4], String> {
        let n = self.job.planner().samples_per_segment();
        let arm_moves =
            |s: &&Segment| matches!(s.kind, SegmentKind::ArmToTask | SegmentKind::ArmToRest);
        for seg in arm.iter().filter(arm_moves) {
            let q_hint = self.model().q_rest;
            let mut c = check_segment(self.job, self.world, &mut self.data, seg, n, &q_hint);
            c.motion_limit_excess = 0.0;
            if c.penalty() > 0.0 {
                return Err(format!(
                    "the arm's {} move is infeasible (collision {:.3} m, joint-limit penalty \
                     {:.3}, tipping deficit {:.1} N)",
                    seg.kind, c.collision_depth_m, c.joint_limit_penalty, c.tipping_deficit_n,
                ));
            }
        }
        Ok(arm)
    }

    /// Task `i` from `here` with the stop `stop`, or why that stop does not work.
    fn visit(
        &mut self,
        i: usize,
        here: &Vector3<f64>,
        stop: Vector3<f64>,
    ) -> Result<Visit, String> {
        let job = self.job;
        let task = &job.tasks()[i];
        let mut stop = stop;
        // Keep θ continuous: turn the short way from the current heading.
        stop.z = here.z + wrap_pi(stop.z - here.z);
        if let Some(why) = self.stop_blocked(&stop) {
            return Err(why);
        }
        let (normal, edge) = job.workspace().edge_facing(&task.approach_direction().xy());
        let dir = task.approach_direction();
        let stop_distance = edge - normal.dot(&stop.xy());
        let back = (self.rules.safe_distance_m - stop_distance).max(0.0);
        let denom = normal.dot(&dir.xy()).max(1e-9);
        let mut safe = Vector3::new(
            stop.x - dir.x * back / denom,
            stop.y - dir.y * back / denom,
            stop.z,
        );
        let mut arm = self.arm_segments(i, &stop)?;
        let safe_is_clear = self.rest_clearance(&safe).distance_m >= self.rules.clearance_m;
        let mut segments = Vec::new();
        let arrival = if safe_is_clear {
            let to_safe = self.moves(here, &safe)?;
            // A route may end a whole turn off: carry it on to the stop.
            let turns = to_safe[to_safe.len() - 1].z - safe.z;
            safe.z += turns;
            stop.z += turns;
            let to_stop = self.moves(&safe, &stop)?;
            segments.extend(self.platform_segments(i, &to_safe));
            to_stop
        } else {
            self.moves(here, &stop)?
        };
        segments.extend(self.platform_segments(i, &arrival));
        let arrived = arrival[arrival.len() - 1];
        if arrived.z != stop.z || arrived != stop {
            arm = self.arm_segments(i, &arrived)?;
        }
        segments.extend(arm);
        let end = if safe_is_clear {
            safe.z = arrived.z;
            let back_out = self.moves(&arrived, &safe)?;
            segments.extend(self.platform_segments(i, &back_out));
            back_out[back_out.len() - 1]
        } else {
            arrived
        };
        Ok(Visit { segments, end })
    }
}

/// The stops tried for a task: the rule's first, then every other reach fraction and
/// heading offset (offsets outer).
fn candidate_stops(model: &RobotModel, task: &Task, rules: &BenchmarkRules) -> Vec<Vector3<f64>> {
    let mut stops = vec![benchmark_stop(model, task, rules)];
    for &offset in &HEADING_OFFSETS_RAD {
        for &kappa in &REACH_FRACTIONS {
            if offset != 0.0 || kappa != rules.reach_fraction {
                stops.push(stop_at(model, task, kappa, offset));
            }
        }
    }
    stops
}

/// The benchmark's segments for `job`, or the task and why no stop of it is feasible.
pub fn benchmark_segments(
    job: &Job,
    rules: &BenchmarkRules,
    world: &CollisionWorld,
    maps: &ReachMaps,
) -> Result<Vec<Segment>, PlanError> {
    let model = job.robot().as_ref();
    let walls = job.workspace().walls();
    let mut ctx = Context {
        job,
        world,
        rules,
        data: model.create_data(),
        router: Router::new(model, world, &walls, rules.clearance_m),
        wide: Router::new(
            model,
            world,
            &walls,
            rules.clearance_m + super::ROUTE_MARGIN_M,
        ),
    };
    let mut segments = Vec::new();
    let mut here = job.start_platform();
    for (i, task) in job.tasks().iter().enumerate() {
        let stops = candidate_stops(model, task, rules);
        let mut first_reason = None;
        let mut visit = stops.iter().find_map(|stop| {
            ctx.visit(i, &here, *stop)
                .map_err(|reason| first_reason.get_or_insert(reason).clone())
                .ok()
        });
        let mut map_reason = None;
        let mut map_tried = 0;
        if visit.is_none() {
            match map_stops(job, maps, world, &mut ctx.data, i, MAP_STOPS) {
                Ok(mut found) => {
                    let rule = stops[0];
                    let nearness = |s: &Vector3<f64>| {
                        (s.xy() - rule.xy()).norm()
                            + HEADING_WEIGHT_M_PER_RAD * wrap_pi(s.z - rule.z).abs()
                    };
                    found.sort_by(|a, b| nearness(a).total_cmp(&nearness(b)));
                    map_tried = found.len();
                    visit = found.iter().find_map(|stop| {
                        ctx.visit(i, &here, *stop)
                            .map_err(|reason| map_reason.get_or_insert(reason).clone())
                            .ok()
                    });
                }
                Err(no_stop) => map_reason = Some(no_stop.to_string()),
            }
        }
        let Some(visit) = visit else {
            return Err(PlanError::Task {
                task: i,
                reason: format!(
                    "no feasible benchmark stop among {} tried (reach fractions 0.3–0.9, \
                     heading offsets up to ±0.2 rad, {map_tried} stops of the reachability \
                     map); at the thesis' stop: {}; at the map's: {}",
                    stops.len() + map_tried,
                    first_reason.unwrap_or_default(),
                    map_reason.unwrap_or_default()
                ),
            });
        };
        segments.extend(visit.segments);
        here = visit.end;
    }
    if let Some(end) = job.end_platform() {
        // The arm rests; the platform drives from where the last task left it.
        let last = job.tasks().len() - 1;
        let end = Vector3::new(end.x, end.y, here.z + wrap_pi(end.z - here.z));
        let legs = ctx.moves(&here, &end).map_err(|why| PlanError::End {
            reason: format!(
                "{why}: the end pose cannot be reached from where the last task (tasks[{last}]) \
                 leaves the platform keeping {:.3} m from the walls and obstacles",
                rules.clearance_m
            ),
        })?;
        segments.extend(ctx.platform_segments(last, &legs));
    }
    Ok(segments)
}

/// Plan `job` with the benchmark method and check the result: the thesis' fixed waypoints
/// and rule durations (slowed where the robot's limits ask), the baseline optimized plans are
/// compared with.
pub fn plan_benchmark(job: &Job) -> Result<Plan, PlanError> {
    plan_benchmark_with(job, &ReachMaps::default())
}

/// [`plan_benchmark`], taking the stops it cannot place by the rule from the slices of
/// `maps`.
pub fn plan_benchmark_with(job: &Job, maps: &ReachMaps) -> Result<Plan, PlanError> {
    let world = job.collision_world();
    let segments = benchmark_plan_segments(job, &world, maps)?;
    assemble_plan(job, PlannerKind::Benchmark, &segments, &world)
}

/// The benchmark plan of a benchmark job: the thesis' plan ([`plan_benchmark`]) with the
/// durations the job's objective and takt time ask for ([`super::retime`]), and its
/// energy–cycle-time curve when the job asks for one.
pub fn plan_benchmark_retimed(job: &Job, maps: &ReachMaps) -> Result<Plan, PlanError> {
    let (mut plan, segments) = retimed_benchmark(job, maps)?;
    plan.pareto = super::pareto_for(job, &segments, &plan, None)?;
    Ok(plan)
}

/// The benchmark's segments retimed as the job asks (a takt time, the fastest cycle) and
/// their plan, without a curve.
pub(crate) fn retimed_benchmark(
    job: &Job,
    maps: &ReachMaps,
) -> Result<(Plan, Vec<Segment>), PlanError> {
    let world = job.collision_world();
    let segments = super::retime(job, benchmark_plan_segments(job, &world, maps)?)?;
    let plan = assemble_plan(job, PlannerKind::Benchmark, &segments, &world)?;
    Ok((plan, segments))
}

/// The benchmark's segments, each stretched where it breaks a motion limit.
fn benchmark_plan_segments(
    job: &Job,
    world: &CollisionWorld,
    maps: &ReachMaps,
) -> Result<Vec<Segment>, PlanError> {
    let rules = BenchmarkRules {
        safe_distance_m: job
            .planner()
            .benchmark_safe_distance_m()
            .unwrap_or(BenchmarkRules::default().safe_distance_m),
        clearance_m: job.required_clearance_m() + super::TIGHTNESS_M,
        ..BenchmarkRules::default()
    };
    let mut segments = benchmark_segments(job, &rules, world, maps)?;
    super::stretch_all(job, &mut segments)?;
    Ok(segments)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn document(n: u32) -> serde_json::Value {
        let path = format!(
            "{}/examples/thesis-case{n}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    fn job(doc: &serde_json::Value) -> Job {
        Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
    }

    fn case(n: u32) -> Job {
        job(&document(n))
    }

    /// Case 1 with floor boxes `(x, y, size x, size y)`, 0.2 m high.
    fn case1_with(boxes: &[[f64; 4]]) -> Job {
        let mut doc = document(1);
        doc["obstacles"] = boxes
            .iter()
            .map(|b| serde_json::json!({"center_m": [b[0], b[1]], "size_m": [b[2], b[3], 0.2]}))
            .collect();
        job(&doc)
    }

    fn platform_moves(plan: &Plan, task: usize) -> usize {
        plan.segments
            .iter()
            .filter(|s| s.task == task && s.kind == SegmentKind::PlatformMove)
            .count()
    }

    #[test]
    fn a_box_on_the_safe_line_is_driven_around_and_the_stops_stay_the_rules() {
        let free = plan_benchmark(&case(1)).unwrap();
        let plan = plan_benchmark(&case1_with(&[[-0.6, 3.8, 0.2, 0.2]])).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        assert_eq!(plan.stops, free.stops);
        assert!(platform_moves(&plan, 1) > platform_moves(&free, 1));
        assert_eq!(platform_moves(&plan, 0), platform_moves(&free, 0));
        assert!(plan.centre_path_m > free.centre_path_m);
        let again = plan_benchmark(&case1_with(&[[-0.6, 3.8, 0.2, 0.2]])).unwrap();
        assert_eq!(plan, again, "deterministic");
    }

    #[test]
    fn a_box_at_the_rules_stop_moves_the_stop() {
        let free = case(1);
        let model = free.robot().as_ref();
        let rules = BenchmarkRules::default();
        let rule = benchmark_stop(model, &free.tasks()[1], &rules);
        // Heading π/2: the platform's rear edge is at y − half_x; a box just inside it.
        let rear = rule.y - model.platform.half_x_m;
        let job = case1_with(&[[rule.x, rear + 0.01, 0.06, 0.06]]);
        let plan = plan_benchmark(&job).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        let stop = plan.stops[1].platform;
        assert!(
            (stop - rule).norm() > 0.01,
            "moved from {rule:?} to {stop:?}"
        );
        let first = benchmark_stop(model, &free.tasks()[0], &rules);
        assert_eq!(plan.stops[0].platform, first);
    }

    #[test]
    fn a_stop_within_the_clearance_of_a_box_moves_though_nothing_touches() {
        let free = case(1);
        let model = free.robot().as_ref();
        let rule = benchmark_stop(model, &free.tasks()[1], &BenchmarkRules::default());
        // A box 1 cm behind the platform's rear edge: clear of it, but within the 2 cm
        // clearance the plan keeps.
        let rear = rule.y - model.platform.half_x_m;
        let job = case1_with(&[[rule.x, rear - 0.01 - 0.03, 0.06, 0.06]]);
        let plan = plan_benchmark(&job).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        assert!((plan.stops[1].platform - rule).norm() > 0.01);
        assert!(plan.feasibility.min_clearance_m.unwrap() >= job.required_clearance_m());
    }

    #[test]
    fn a_task_next_to_a_room_corner_takes_the_nearest_stop_of_the_reachability_map() {
        // The third task 0.6 m from the east wall: facing it, the platform reaches 0.86 m
        // east of the task (the arm base sits at its front left corner), into the wall, at
        // every reach fraction and heading offset of the rule.
        let mut doc = document(1);
        doc["tasks"][2]["position_m"][0] = 2.4.into();
        let job = job(&doc);
        let model = job.robot().as_ref();
        let rules = BenchmarkRules::default();
        for stop in candidate_stops(model, &job.tasks()[2], &rules) {
            let east = crate::math::world_from_platform(&stop) * nalgebra::Point3::origin();
            assert!(
                east.x + 0.8 * model.platform.half_y_m > job.workspace().x_max_m(),
                "{stop:?}"
            );
        }
        let plan = plan_benchmark(&job).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
        let free = plan_benchmark(&case(1)).unwrap();
        assert_eq!(plan.stops[0].platform, free.stops[0].platform);
        assert_eq!(plan.stops[1].platform, free.stops[1].platform);
        let map = map_stops(
            &job,
            &ReachMaps::default(),
            &job.collision_world(),
            &mut model.create_data(),
            2,
            MAP_STOPS,
        )
        .unwrap();
        let chosen = plan.stops[2].platform;
        assert!(
            map.iter()
                .any(|s| (s.xy() - chosen.xy()).norm() < 1e-12
                    && wrap_pi(s.z - chosen.z).abs() < 1e-9),
            "{chosen:?} is none of the map's stops"
        );
    }

    #[test]
    fn a_task_without_any_feasible_stop_is_named_with_the_reason() {
        // A box filling the room in front of the second task's wall.
        let job = case1_with(&[[0.4, 4.2, 1.6, 1.4]]);
        let err = plan_benchmark(&job).unwrap_err();
        let PlanError::Task { task, reason } = &err else {
            panic!("{err}");
        };
        assert_eq!(*task, 1, "{err}");
        assert!(reason.contains("no feasible benchmark stop"), "{reason}");
        assert!(reason.contains("obstacles[0]"), "{reason}");
    }

    /// Table 5.4's benchmark cases in the empty room: the thesis' rule unchanged, the
    /// energies bit for bit as the rule and the energy integral give them (case 1: 379.01 J,
    /// case 4: 500.88 J).
    #[test]
    fn the_rule_is_kept_bit_for_bit_where_the_room_is_free() {
        for (n, bits, segments) in [
            (1, 0x4077b02d897e80c0u64, 21),
            (4, 0x407f4e0b3e725ed0, 28),
            (5, 0x407f4e0b3e725ed0, 28),
        ] {
            let plan = plan_benchmark(&case(n)).unwrap();
            let e = plan.energy.total_j();
            assert!(plan.feasible, "case {n}");
            assert_eq!(plan.segments.len(), segments, "case {n}");
            assert_eq!(e.to_bits(), bits, "case {n}: {e} J = {:#x}", e.to_bits());
        }
        let plan = plan_benchmark(&case(1)).unwrap();
        assert_eq!(format!("{:.2}", plan.energy.total_j()), "379.01");
    }
}
