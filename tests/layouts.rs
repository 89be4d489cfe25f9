//! Generated plant layouts (tests/support/layouts.rs): the generator is deterministic and its
//! documents validate with the tasks where it says; the reference search finds stops where
//! they exist; and the optimizer plans, with an independently checked certificate, at least
//! 99 % of the layouts whose every task has a reference stop.
//!
//! The property test plans `MMPLAN_LAYOUT_JOBS` layouts (default 200, seeds 0..n) plus the
//! [`REGRESSION_SEEDS`] and prints every failure with its seed, task and reason.

#[path = "support/layouts.rs"]
mod generator;

use generator::{
    APPROACH_M, CLEARANCE_M, ConnectivityGrid, Layout, MAX_HEADING_DEVIATION_RAD, MAX_OBSTACLES,
    MAX_TASKS, ObstacleKind, PLANNER_HAS_CLEARANCE_OPTION, ROOM_X_M, ROOM_Y_M, ReferenceSearch,
    TASK_ABOVE_WALL_M, TASK_Z_M, Unsolvable, WALL_HEIGHT_M, Wall, layout,
};
use mmplan::collision::CollisionWorld;
use mmplan::job::{Job, JobLimits, Task, TaskDoc};
use mmplan::kinematics::forward_kinematics;
use mmplan::planning::{Plan, PlanControl, TaskMargins, choose_task_configuration, plan};
use mmplan::robot::{RobotData, RobotModel};
use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, PI};
use std::time::Instant;

/// Layouts the planner failed on; each must be planned with a certificate. The first six
/// had plans the planner called feasible that penetrate an obstacle between two samples
/// (by 0.3–4 mm); 0, 4, 9 and 24 stand for stage 1 finding no stop (at the stop, on the path
/// into it, singular task lines, joint limits) although the reference has one; 10 and 105
/// for tasks whose only stops lie off the thesis' stop parametrisation; 133 for a task line
/// along a joint limit; 147 for a routed path passing an obstacle at the clearance; 178 for
/// a path after a route that ended whole turns away; 199 for σ_min(J) dipping below the
/// margin between the stop search's check points; 64 for an arm move whose search ends
/// penalized on its first random stream and feasible on a restart.
const REGRESSION_SEEDS: &[u64] = &[
    85, 92, 118, 119, 166, 193, 0, 4, 9, 24, 10, 105, 133, 147, 178, 199, 64,
];

/// Smallest share of the solvable layouts the optimizer must plan.
const REQUIRED_PASS_RATE: f64 = 0.99;

/// Iteration cap of each optimization: small, so that 200 layouts plan in a few minutes
/// (`MMPLAN_LAYOUT_ITERATIONS` overrides it).
const MAX_ITERATIONS: u32 = 30;
/// Wall-clock budget of each job [s]: generous, so that the iteration caps, not the
/// machine's speed, decide every plan.
const TIME_BUDGET_S: f64 = 60.0;

/// The optimizer with a small budget.
fn planner_options(seed: u64) -> serde_json::Value {
    let iterations = std::env::var("MMPLAN_LAYOUT_ITERATIONS")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .unwrap_or(MAX_ITERATIONS);
    serde_json::json!({
        "kind": "optimized",
        "seed": seed,
        "max_iterations": iterations,
        "time_budget_s": TIME_BUDGET_S,
    })
}

fn layout_count() -> u64 {
    std::env::var("MMPLAN_LAYOUT_JOBS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200)
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

// ---------------------------------------------------------------------------------------
// The generator

#[test]
fn the_generator_is_deterministic() {
    for seed in [0, 1, 17, 199] {
        let (a, b) = (layout(seed), layout(seed));
        assert_eq!(a, b, "seed {seed}");
        assert_eq!(
            a.json(planner_options(0)),
            b.json(planner_options(0)),
            "seed {seed}"
        );
    }
    assert_ne!(layout(3).document, layout(4).document);
}

/// Where a task sits in its wall: which wall's thickness band holds it, and its distance
/// along the wall from the wall's nearer end.
fn wall_of(job: &Job, task: &Task) -> Option<(Wall, f64)> {
    let ws = job.workspace();
    let (t, p) = (ws.wall_thickness_m(), task.position_m());
    let within = |v: f64, lo: f64, hi: f64| (lo..=hi).contains(&v);
    let (x0, x1, y0, y1) = (ws.x_min_m(), ws.x_max_m(), ws.y_min_m(), ws.y_max_m());
    let along_x = within(p.x, x0, x1);
    let along_y = within(p.y, y0, y1);
    let end_x = (p.x - x0).min(x1 - p.x);
    let end_y = (p.y - y0).min(y1 - p.y);
    if along_y && within(p.x, x0 - t, x0) {
        Some((Wall::XMin, end_y))
    } else if along_y && within(p.x, x1, x1 + t) {
        Some((Wall::XMax, end_y))
    } else if along_x && within(p.y, y0 - t, y0) {
        Some((Wall::YMin, end_x))
    } else if along_x && within(p.y, y1, y1 + t) {
        Some((Wall::YMax, end_x))
    } else {
        None
    }
}

#[test]
fn every_layout_validates_with_its_tasks_on_the_walls_at_the_stated_heights() {
    let mut sizes = Vec::new();
    let (mut off_origin, mut corner_tasks, mut low, mut high, mut near_corner_starts) =
        (0, 0, 0, 0, 0);
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    let mut walls: BTreeMap<String, usize> = BTreeMap::new();
    let model = RobotModel::vincitech();
    for seed in 0..200 {
        let l = layout(seed);
        let job = l.job(planner_options(0));
        let ws = job.workspace();
        let (w, d) = (ws.width_x_m(), ws.depth_y_m());
        assert!(
            (ROOM_X_M.0 - 0.01..=ROOM_X_M.1 + 0.01).contains(&w),
            "seed {seed}: {w}"
        );
        assert!(
            (ROOM_Y_M.0 - 0.01..=ROOM_Y_M.1 + 0.01).contains(&d),
            "seed {seed}: {d}"
        );
        sizes.push((w * d).round() as i64);
        off_origin += usize::from(ws.x_min_m() != 0.0 || ws.y_min_m() != 0.0);
        let h = ws.wall_height_m();
        assert!(
            (WALL_HEIGHT_M.0..=WALL_HEIGHT_M.1).contains(&h),
            "seed {seed}"
        );
        assert!(job.obstacles().len() <= MAX_OBSTACLES, "seed {seed}");
        assert!((1..=MAX_TASKS).contains(&job.tasks().len()), "seed {seed}");
        for (i, t) in job.tasks().iter().enumerate() {
            let (wall, end) =
                wall_of(&job, t).unwrap_or_else(|| panic!("seed {seed} task {i} not in a wall"));
            assert_eq!(wall, l.spots[i].wall, "seed {seed} task {i}");
            assert!(
                end >= 0.3 - 1e-9,
                "seed {seed} task {i}: {end} m from the corner"
            );
            corner_tasks += usize::from(end <= 0.7 + 1e-9);
            *walls.entry(format!("{wall:?}")).or_default() += 1;
            let z = t.position_m().z;
            assert!(z >= h + TASK_ABOVE_WALL_M - 1e-12, "seed {seed} task {i}");
            assert!(
                (TASK_Z_M.0..=TASK_Z_M.1).contains(&z),
                "seed {seed} task {i}: z {z}"
            );
            low += usize::from(z < 0.35);
            high += usize::from(z > 0.8);
            let dev = wrap(t.heading_rad() - wall.into_wall_heading()).abs();
            assert!(
                dev <= MAX_HEADING_DEVIATION_RAD + 1e-12,
                "seed {seed} task {i}"
            );
            let a = t.approach_distance_m();
            assert!(
                (APPROACH_M.0..=APPROACH_M.1).contains(&a),
                "seed {seed} task {i}"
            );
        }
        // The wall spots stay free and the room stays connected.
        let obstacles = l.obstacle_rects();
        for (k, o) in obstacles.iter().enumerate() {
            for (i, s) in l.spot_rects().iter().enumerate() {
                assert!(!o.overlaps(s, 0.0), "seed {seed}: obstacle {k} on task {i}");
            }
        }
        assert!(
            ConnectivityGrid::new(&model, &l.room, &obstacles).is_connected(),
            "seed {seed}"
        );
        for k in &l.obstacle_kinds {
            *kinds.entry(format!("{k:?}")).or_default() += 1;
        }
        near_corner_starts += usize::from(l.start_near_corner);
    }
    sizes.sort();
    sizes.dedup();
    assert!(sizes.len() >= 20, "room sizes {sizes:?}");
    assert!(off_origin >= 100, "{off_origin} rooms off the origin");
    assert!(corner_tasks >= 100, "{corner_tasks} corner tasks");
    assert!(low >= 20 && high >= 20, "low {low}, high {high}");
    assert_eq!(walls.len(), 4, "{walls:?}");
    for k in [
        ObstacleKind::Rack,
        ObstacleKind::Pillar,
        ObstacleKind::Corridor,
        ObstacleKind::Scattered,
    ] {
        assert!(
            kinds.get(&format!("{k:?}")).copied().unwrap_or(0) >= 10,
            "{kinds:?}"
        );
    }
    assert!(near_corner_starts >= 20, "{near_corner_starts}");
}

#[test]
fn the_clearance_option_constant_matches_the_validator() {
    let text = std::fs::read_to_string(format!(
        "{}/examples/thesis-case2.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["planner"]["clearance_m"] = serde_json::json!(CLEARANCE_M);
    let accepted = Job::from_json_str(&doc.to_string(), &JobLimits::default()).is_ok();
    assert_eq!(
        accepted, PLANNER_HAS_CLEARANCE_OPTION,
        "planner.clearance_m accepted: {accepted}; set PLANNER_HAS_CLEARANCE_OPTION to match"
    );
}

// ---------------------------------------------------------------------------------------
// The reference search

fn thesis_case(n: usize) -> Job {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    Job::from_json_str(
        &std::fs::read_to_string(path).unwrap(),
        &JobLimits::default(),
    )
    .unwrap()
}

#[test]
fn the_reference_finds_a_stop_for_a_thesis_task() {
    let job = thesis_case(1);
    let search = ReferenceSearch::new(&job);
    let stop = search
        .stop(&job.tasks()[0])
        .expect("thesis case 1, task 0 has a stop");
    // The stop it reports is clear and reaches the task start.
    let model = job.robot();
    let world = job.collision_world();
    let mut data = model.create_data();
    let state = State {
        platform: stop.platform,
        q: stop.q_start,
    };
    assert_eq!(state.check(model, &world, &mut data, 0.0), None);
    forward_kinematics(model, &mut data, &stop.platform, &stop.q_start);
    let tip = data.world_from_frame[6].translation.vector;
    assert!((tip - job.tasks()[0].start_point_m()).norm() < 1e-9);
}

#[test]
fn every_reference_stop_passes_the_planners_own_task_check() {
    for seed in 0..20 {
        let job = layout(seed).job(planner_options(0));
        let Ok(stops) = ReferenceSearch::new(&job).job_stops(&job) else {
            continue;
        };
        let model = job.robot();
        let world = job.collision_world();
        let mut data = model.create_data();
        for (i, (task, stop)) in job.tasks().iter().zip(&stops).enumerate() {
            let state = State {
                platform: stop.platform,
                q: model.q_rest,
            };
            assert_eq!(
                state.check(model, &world, &mut data, 0.0),
                None,
                "seed {seed}"
            );
            let config = choose_task_configuration(
                model,
                &mut data,
                &stop.platform,
                task,
                &TaskMargins::of(&job),
                Some(&world),
                &model.q_rest,
            );
            assert!(config.is_ok(), "seed {seed} task {i}: {config:?}");
        }
    }
}

#[test]
fn the_reference_finds_no_stop_for_a_task_1_5_m_above_the_floor() {
    let job = thesis_case(1);
    let task = Task::try_from(TaskDoc {
        position_m: [-2.0, 5.05, 1.5],
        heading_rad: FRAC_PI_2,
        approach_distance_m: 0.1,
        after: vec![],
    })
    .unwrap();
    assert_eq!(ReferenceSearch::new(&job).stop(&task), None);
}

/// Thesis case 1 started at the south of its room, with a rack across the room at
/// y = 2.5 m from the west wall to `rack_east_m` (the tasks stand on the north wall).
fn case1_behind_a_rack(rack_east_m: f64) -> Job {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["start"] = serde_json::json!({"x_m": -2.0, "y_m": 0.3, "theta_rad": 0.0});
    let (x0, x1) = (-3.0, rack_east_m);
    doc["obstacles"] = serde_json::json!([{
        "center_m": [0.5 * (x0 + x1), 2.5],
        "size_m": [x1 - x0, 0.3, 1.2],
        "yaw_rad": 0.0
    }]);
    Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap()
}

#[test]
fn the_reference_calls_a_task_behind_a_rack_across_the_room_unsolvable() {
    let job = case1_behind_a_rack(3.0);
    let search = ReferenceSearch::new(&job);
    assert!(
        search.stop(&job.tasks()[0]).is_some(),
        "the stop itself is valid"
    );
    assert_eq!(
        search.job_stops(&job),
        Err(Unsolvable {
            task: 0,
            stop_exists: true
        })
    );
}

#[test]
fn the_reference_reaches_a_task_through_a_gap_the_robot_fits_and_not_through_a_narrower_one() {
    // The footprint with the clearance is 2 (half_x + 0.02) long and 2 (half_y + 0.02)
    // wide; a gap of its width plus 10 cm lets it through, one of its width less 5 cm not.
    let model = thesis_case(1).robot().as_ref().clone();
    let width = 2.0 * (model.platform.half_x_m.min(model.platform.half_y_m) + CLEARANCE_M);
    let through = case1_behind_a_rack(3.0 - width - 0.10);
    let stops = ReferenceSearch::new(&through)
        .job_stops(&through)
        .expect("the gap lets the robot through");
    assert_eq!(stops.len(), 3);
    let blocked = case1_behind_a_rack(3.0 - width + 0.05);
    assert!(
        ReferenceSearch::new(&blocked)
            .job_stops(&blocked)
            .is_err_and(|u| u.stop_exists)
    );
}

// ---------------------------------------------------------------------------------------
// The certificate

/// A platform pose and arm configuration.
struct State {
    platform: Vector3<f64>,
    q: Vector6<f64>,
}

impl State {
    /// What is wrong with the state beyond `tolerance` [m, rad]: joint limits, the platform
    /// or the arm penetrating the world (or the arm its own platform or the floor).
    fn check(
        &self,
        model: &RobotModel,
        world: &CollisionWorld,
        data: &mut RobotData,
        tolerance: f64,
    ) -> Option<String> {
        let excess = model.limit_excess(&self.q);
        if excess > tolerance {
            return Some(format!("joint limits exceeded ({excess:.2e} rad)"));
        }
        forward_kinematics(model, data, &self.platform, &self.q);
        let p = world.platform_penetration(model, &data.world_from_platform);
        if p.depth_m > tolerance {
            return Some(format!(
                "platform penetrates the world ({}, {:.2e} m)",
                p.hit.map(|h| h.describe(model)).unwrap_or_default(),
                p.depth_m
            ));
        }
        let a = world.arm_penetration(model, data);
        if a.depth_m > tolerance {
            return Some(format!(
                "arm penetrates the world ({}, {:.2e} m)",
                a.hit.map(|h| h.describe(model)).unwrap_or_default(),
                a.depth_m
            ));
        }
        None
    }
}

/// Cubic Hermite interpolation at fraction `s` of an interval of `dt` seconds.
fn hermite<const N: usize>(
    a: &nalgebra::SVector<f64, N>,
    da: &nalgebra::SVector<f64, N>,
    b: &nalgebra::SVector<f64, N>,
    db: &nalgebra::SVector<f64, N>,
    dt: f64,
    s: f64,
) -> nalgebra::SVector<f64, N> {
    let (s2, s3) = (s * s, s * s * s);
    a * (2.0 * s3 - 3.0 * s2 + 1.0)
        + da * ((s3 - 2.0 * s2 + s) * dt)
        + b * (-2.0 * s3 + 3.0 * s2)
        + db * ((s3 - s2) * dt)
}

/// Penetration and limit tolerance at the stored samples [m, rad] ...
const SAMPLE_TOLERANCE: f64 = 1e-9;
/// ... and between them, where the cubic only approximates the trajectory [m, rad].
const INTERPOLATION_TOLERANCE: f64 = 1e-4;
/// Interpolated points checked in each interval between two samples.
const POINTS_PER_INTERVAL: usize = 4;

/// Check the plan's certificate independently: the planner calls it feasible, and at every
/// sample and at interpolated points between samples the robot stays within the joint
/// limits and out of the world.
fn certificate(job: &Job, plan: &Plan) -> Result<(), (Option<usize>, String)> {
    if !plan.feasible {
        return Err((
            plan.feasibility.violations.first().map(|v| v.task),
            format!("infeasible plan: {}", plan.feasibility.describe()),
        ));
    }
    let task_of = |k: usize| {
        plan.samples
            .get(k)
            .and_then(|s| plan.segments.get(s.segment))
            .map(|s| s.task)
    };
    let model = job.robot();
    let world = job.collision_world();
    let mut data = model.create_data();
    for (k, s) in plan.samples.iter().enumerate() {
        let state = State {
            platform: s.platform,
            q: s.q,
        };
        if let Some(e) = state.check(model, &world, &mut data, SAMPLE_TOLERANCE) {
            return Err((
                task_of(k),
                format!("{e} at a sample (sample {k}, t = {:.3} s)", s.t_s),
            ));
        }
    }
    for (k, w) in plan.samples.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let dt = b.t_s - a.t_s;
        if dt <= 0.0 {
            continue;
        }
        for p in 1..=POINTS_PER_INTERVAL {
            let s = p as f64 / (POINTS_PER_INTERVAL + 1) as f64;
            let state = State {
                platform: hermite(
                    &a.platform,
                    &a.platform_velocity,
                    &b.platform,
                    &b.platform_velocity,
                    dt,
                    s,
                ),
                q: hermite(&a.q, &a.qd, &b.q, &b.qd, dt, s),
            };
            if let Some(e) = state.check(model, &world, &mut data, INTERPOLATION_TOLERANCE) {
                return Err((
                    task_of(k + 1),
                    format!(
                        "{e} between samples (samples {k}–{}, t = {:.3} s)",
                        k + 1,
                        a.t_s + s * dt
                    ),
                ));
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The property

/// What became of one layout.
enum Outcome {
    /// A task without a reference stop the platform can reach.
    Unsolvable(Unsolvable),
    Certified,
    Failed {
        task: Option<usize>,
        reason: String,
    },
}

fn run(l: &Layout) -> Outcome {
    let job = l.job(planner_options(l.seed));
    if let Err(why) = ReferenceSearch::new(&job).job_stops(&job) {
        return Outcome::Unsolvable(why);
    }
    match plan(
        &job,
        PlanControl {
            cancel: None,
            progress: None,
            clock: None,
            reach: Some(crate::shared_maps::maps()),
        },
    ) {
        Err(mmplan::planning::PlanError::Task { task, reason }) => Outcome::Failed {
            task: Some(task),
            reason,
        },
        Err(e) => Outcome::Failed {
            task: None,
            reason: e.to_string(),
        },
        Ok(result) => match certificate(&job, &result.plan) {
            Ok(()) => Outcome::Certified,
            Err((task, reason)) => Outcome::Failed { task, reason },
        },
    }
}

/// The reason without its details and numbers, to group failures by.
fn reason_group(reason: &str) -> String {
    let mut depth = 0usize;
    let mut head = String::new();
    for c in reason.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ if depth == 0 => head.push(if c.is_ascii_digit() { '#' } else { c }),
            _ => {}
        }
    }
    head.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A layout the optimizer failed on: seed, task (when known), reason.
type Failure = (u64, Option<usize>, String);

/// Plan `seeds` and report; returns (solvable, certified, failures).
fn property(seeds: &[u64]) -> (usize, usize, Vec<Failure>) {
    let t0 = Instant::now();
    let outcomes: Vec<(u64, Outcome, f64)> = seeds
        .par_iter()
        .map(|&seed| {
            let t = Instant::now();
            let o = run(&layout(seed));
            (seed, o, t.elapsed().as_secs_f64())
        })
        .collect();
    let mut solvable = 0;
    let mut certified = 0;
    let mut failures = Vec::new();
    let mut unsolvable: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for (seed, o, _) in &outcomes {
        match o {
            Outcome::Unsolvable(Unsolvable { task, stop_exists }) => {
                let l = layout(*seed);
                let s = &l.spots[*task];
                let z = l.document.tasks[*task].position_m[2];
                let why = if *stop_exists {
                    "unreachable"
                } else if z > 0.8 {
                    "high"
                } else if z < 0.4 {
                    "low"
                } else if s.corner_distance_m <= 0.7 {
                    "corner"
                } else {
                    "other"
                };
                unsolvable.entry(why.into()).or_default().push(*seed);
            }
            Outcome::Certified => {
                solvable += 1;
                certified += 1;
            }
            Outcome::Failed { task, reason } => {
                solvable += 1;
                failures.push((*seed, *task, reason.clone()));
            }
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let slowest = outcomes.iter().map(|o| o.2).fold(0.0, f64::max);
    println!(
        "layouts: {} planned, {solvable} solvable by the reference, {certified} certified \
         ({:.1} %), {:.0} s wall, slowest layout {slowest:.1} s",
        seeds.len(),
        100.0 * certified as f64 / solvable.max(1) as f64,
        wall
    );
    for (why, s) in &unsolvable {
        println!(
            "  unsolvable (the first task without a reachable stop is {why}): {} {s:?}",
            s.len()
        );
    }
    let mut groups: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    for (seed, task, reason) in &failures {
        println!("  FAIL seed {seed} task {task:?}: {reason}");
        groups.entry(reason_group(reason)).or_default().push(*seed);
    }
    for (g, s) in &groups {
        println!("  failure group ({}): {g}: {s:?}", s.len());
    }
    (solvable, certified, failures)
}

#[test]
#[ignore = "plans 200 layouts, about 4 minutes on two cores: cargo test --test suite \
            layouts:: -- --ignored. At 30 iterations with the layout's seed as the planner \
            seed it certifies 175 of 176 (99.4 %; seed 84 ends without a stop for a task at \
            0.89 m that the map's grid misses); with the default options (seed 0), 176 of 176 \
            (cargo bench --bench layouts)"]
fn the_optimizer_plans_99_percent_of_the_solvable_layouts() {
    let mut seeds: Vec<u64> = (0..layout_count()).collect();
    seeds.extend(REGRESSION_SEEDS);
    seeds.sort();
    seeds.dedup();
    let (solvable, certified, _) = property(&seeds);
    assert!(solvable > 0, "no layout is solvable");
    let rate = certified as f64 / solvable as f64;
    assert!(
        rate >= REQUIRED_PASS_RATE,
        "{certified} of {solvable} solvable layouts certified ({:.1} %, need {:.0} %)",
        100.0 * rate,
        100.0 * REQUIRED_PASS_RATE
    );
}

#[test]
fn the_regression_seeds_are_planned() {
    let (_, _, failures) = property(REGRESSION_SEEDS);
    assert!(failures.is_empty(), "{failures:?}");
}

/// Seed 41 with the default planner options: its plan with durations allocated within the
/// rule's cycle fails the arm-collision check (link 4 in a wall on an arm move); the plan of
/// the rule's durations passes, and is the job's.
#[test]
fn a_plan_whose_allocated_durations_fail_its_checks_is_planned_with_the_rules_durations() {
    // A budget no run of the test profile reaches: the iteration caps decide both plans.
    let text = layout(41).json(serde_json::json!({"time_budget_s": 3600.0}));
    let job = Job::from_json_str(&text, &JobLimits::default()).unwrap();
    let result = plan(&job, crate::shared_maps::control()).unwrap();
    assert!(
        result.plan.feasible,
        "{}",
        result.plan.feasibility.describe()
    );
    let fallback = result
        .plan
        .optimization
        .as_ref()
        .and_then(|o| o.fallback.clone())
        .unwrap_or_default();
    assert!(
        fallback.contains("planned with the rule's durations"),
        "{fallback}"
    );
}
