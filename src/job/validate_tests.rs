//! Bad-input tests of the job validation: each asserts the exact field path and rule.

use super::reach::reach_shortfall_m;
use super::*;
use crate::robot::RobotSpec;
use std::f64::consts::FRAC_PI_2;

/// Case 3 of the thesis (Table 5.1 tasks, Table 5.3 obstacles), a valid job.
fn case3() -> JobDocument {
    serde_json::from_str(
        r#"{
          "workspace": {"x_min_m": -3, "x_max_m": 3, "y_min_m": -1, "y_max_m": 5,
                        "wall_height_m": 0.5},
          "obstacles": [{"center_m": [-1, 4.5], "size_m": [0.1, 0.1, 0.2]},
                        {"center_m": [1, 4.5], "size_m": [0.1, 0.1, 0.2]}],
          "start": {"x_m": -2.25, "y_m": 3, "theta_rad": 1.5707963267948966},
          "tasks": [{"position_m": [-2, 5.05, 0.7], "heading_rad": 1.5707963267948966},
                    {"position_m": [0, 5.15, 0.7], "heading_rad": 1.5707963267948966},
                    {"position_m": [2, 5.05, 0.79], "heading_rad": 1.5707963267948966}]
        }"#,
    )
    .unwrap()
}

fn errors(doc: JobDocument) -> Vec<String> {
    errors_with(doc, &JobLimits::default())
}

fn errors_with(doc: JobDocument, limits: &JobLimits) -> Vec<String> {
    match Job::from_document(doc, limits) {
        Ok(_) => vec![],
        Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
    }
}

/// Apply `edit` to case 3 and return the errors.
fn errors_after(edit: impl FnOnce(&mut JobDocument)) -> Vec<String> {
    let mut doc = case3();
    edit(&mut doc);
    errors(doc)
}

#[test]
fn the_thesis_case_3_is_valid_and_resolves_defaults() {
    let job = Job::try_from(case3()).unwrap();
    assert_eq!(job.tasks().len(), 3);
    assert_eq!(job.obstacles().len(), 2);
    assert_eq!(job.tasks()[1].approach_distance_m(), 0.1);
    assert_eq!(job.workspace().wall_thickness_m(), 0.1);
    assert_eq!(*job.planner(), PlannerOptions::default());
    assert_eq!(job.planner().kind(), PlannerKind::Optimized);
    assert!(Arc::ptr_eq(job.robot(), &default_robot()));
}

use std::sync::Arc;

#[test]
fn a_non_finite_number_names_its_field() {
    assert_eq!(
        errors_after(|d| d.workspace.x_min_m = f64::NAN),
        ["workspace.x_min_m: must be finite"]
    );
    assert_eq!(
        errors_after(|d| d.tasks[0].position_m[2] = f64::INFINITY),
        ["tasks[0].position_m[2]: must be finite"]
    );
    assert_eq!(
        errors_after(|d| d.start.theta_rad = f64::NAN),
        ["start.theta_rad: must be finite"]
    );
    assert_eq!(
        errors_after(|d| d.obstacles[1].yaw_rad = f64::NEG_INFINITY),
        ["obstacles[1].yaw_rad: must be finite"]
    );
}

#[test]
fn workspace_bounds_must_be_ordered() {
    assert_eq!(
        errors_after(|d| d.workspace.x_max_m = -3.0),
        ["workspace.x_max_m: must be greater than x_min_m"]
    );
    assert_eq!(
        errors_after(|d| d.workspace.y_min_m = 6.0),
        ["workspace.y_max_m: must be greater than y_min_m"]
    );
}

#[test]
fn walls_must_have_positive_height_and_thickness() {
    assert_eq!(
        errors_after(|d| {
            d.workspace.wall_height_m = 0.0;
            d.workspace.wall_thickness_m = -0.1;
        }),
        [
            "workspace.wall_height_m: must be positive",
            "workspace.wall_thickness_m: must be positive"
        ]
    );
}

#[test]
fn a_workspace_smaller_than_the_footprint_is_rejected() {
    // 0.8 × 0.8 m: the 0.7 × 0.9 m footprint fits in neither orientation. The checks that
    // need room for the platform are skipped, so this is the only error.
    assert_eq!(
        errors_after(|d| {
            d.workspace = WorkspaceDoc {
                x_min_m: 0.0,
                x_max_m: 0.8,
                y_min_m: 0.0,
                y_max_m: 0.8,
                wall_height_m: 0.5,
                wall_thickness_m: 0.1,
            };
            d.obstacles.clear();
        }),
        ["workspace: must be large enough for the platform footprint (0.70 × 0.90 m)"]
    );
}

#[test]
fn a_job_needs_at_least_one_task() {
    assert_eq!(
        errors_after(|d| d.tasks.clear()),
        ["tasks: must have at least 1 element"]
    );
}

#[test]
fn task_and_obstacle_counts_are_limited() {
    assert_eq!(
        errors_after(|d| {
            let t = d.tasks[0].clone();
            d.tasks = vec![t; 70];
        }),
        ["tasks: must have at most 64 elements (has 70)"]
    );
    let limits = JobLimits {
        max_tasks: 3,
        max_obstacles: 1,
    };
    assert_eq!(
        errors_with(case3(), &limits),
        ["obstacles: must have at most 1 elements (has 2)"]
    );
}

#[test]
fn a_task_heading_must_be_finite() {
    assert_eq!(
        errors_after(|d| d.tasks[1].heading_rad = f64::NAN),
        ["tasks[1].heading_rad: must be finite"]
    );
}

#[test]
fn the_approach_distance_must_be_positive_and_at_most_one_metre() {
    assert_eq!(
        errors_after(|d| d.tasks[0].approach_distance_m = 0.0),
        ["tasks[0].approach_distance_m: must be positive"]
    );
    assert_eq!(
        errors_after(|d| d.tasks[2].approach_distance_m = 1.5),
        ["tasks[2].approach_distance_m: must be at most 1 m"]
    );
}

#[test]
fn obstacle_sizes_must_be_positive() {
    assert_eq!(
        errors_after(|d| d.obstacles[0].size_m[2] = 0.0),
        ["obstacles[0].size_m[2]: must be positive"]
    );
}

#[test]
fn an_obstacle_entirely_outside_the_workspace_is_rejected() {
    assert_eq!(
        errors_after(|d| d.obstacles[1].center_m = [1.0, 5.2]),
        ["obstacles[1]: must lie inside or overlap the workspace"]
    );
    // One straddling the edge is fine (it merges with the wall).
    assert!(errors_after(|d| d.obstacles[1].center_m = [1.0, 5.04]).is_empty());
}

#[test]
fn the_start_footprint_must_lie_inside_the_workspace() {
    // θ = π/2: the 0.9 m side lies along world x, so the footprint spans x ± 0.45.
    assert_eq!(
        errors_after(|d| d.start.x_m = -2.75),
        ["start: the platform footprint must lie entirely inside the workspace (0.200 m outside)"]
    );
}

#[test]
fn a_start_pose_whose_tucked_arm_sits_in_a_wall_is_rejected() {
    // θ = π/2 and x = −2.55: the footprint touches the x = −3 wall. The tucked tool hangs
    // 0.53 m from the centre along platform +y (world −x), its capsule spanning
    // x ∈ [−3.105, −3.055] below the wall top: the shortest way out of the 0.1 m wall
    // (x ∈ [−3.1, −3]) is through its back face, 0.045 m.
    assert_eq!(
        errors_after(|d| d.start.x_m = -2.55),
        ["start: the arm in its rest pose collides (link4 in wall x_min, 0.045 m deep)"]
    );
}

#[test]
fn a_task_below_the_floor_is_rejected() {
    assert_eq!(
        errors_after(|d| d.tasks[1].position_m[2] = -0.05),
        ["tasks[1].position_m[2]: must be above the floor (> 0)"]
    );
}

#[test]
fn an_obstacle_under_the_start_footprint_is_rejected() {
    // The footprint spans y ∈ [2.65, 3.35] at θ = π/2; a yawed box at its edge overlaps it.
    assert_eq!(
        errors_after(|d| {
            d.obstacles[1].center_m = [-2.25, 3.38];
            d.obstacles[1].yaw_rad = 0.7;
        }),
        ["obstacles[1]: overlaps the platform at the start pose"]
    );
    assert!(errors_after(|d| d.obstacles[1].center_m = [-2.25, 3.42]).is_empty());
}

#[test]
fn an_invalid_robot_is_reported_under_robot() {
    let mut spec = RobotSpec::vincitech();
    spec.platform.mass_kg = -30.0;
    assert_eq!(
        errors_after(|d| d.robot = Some(spec)),
        ["robot.platform.mass_kg: must be positive"]
    );
}

#[test]
fn a_task_beyond_reach_from_every_platform_position_is_rejected() {
    // Wrist (2, 5.6, 0.7); the arm base comes no closer than 0.035 m to the y = 5 wall, so the
    // shoulder stays at y ≤ 4.965 and z = 0.4: √(0.635² + 0.3²) − 0.5 = 0.2023 m.
    assert_eq!(
        errors_after(|d| d.tasks[2].position_m = [2.0, 5.8, 0.7]),
        [
            "tasks[2].position_m: unreachable from every platform position inside the workspace \
             (0.20 m beyond reach)"
        ]
    );
    // Too high above a reachable spot: Δz = 1.5 − 0.4 = 1.1 m, 0.6 m beyond the 0.5 m reach.
    assert_eq!(
        errors_after(|d| d.tasks[0].position_m[2] = 1.5),
        [
            "tasks[0].position_m: unreachable from every platform position inside the workspace \
             (0.60 m beyond reach)"
        ]
    );
}

#[test]
fn the_reach_shortfall_matches_a_brute_force_search_over_shoulder_positions() {
    let job = Job::try_from(case3()).unwrap();
    let model = job.robot();
    let ws = job.workspace();
    for (position, heading) in [
        ([2.0, 5.8, 0.7], FRAC_PI_2),
        ([3.4, 5.4, 0.2], 0.3),
        ([-3.5, 0.0, 1.0], 2.0),
        ([0.0, 5.15, 0.7], FRAC_PI_2),
    ] {
        let task = Task::try_from(TaskDoc {
            position_m: position,
            heading_rad: heading,
            approach_distance_m: 0.1,
            after: vec![],
        })
        .unwrap();
        let (s, c) = heading.sin_cos();
        let wrist = [position[0] - 0.2 * c, position[1] - 0.2 * s, position[2]];
        // Arm base anywhere 0.035 m or more inside the walls, shoulder 0.4 m above the floor.
        let n = 600;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                let x = -2.965 + 5.93 * i as f64 / n as f64;
                let y = -0.965 + 5.93 * j as f64 / n as f64;
                let d =
                    ((x - wrist[0]).powi(2) + (y - wrist[1]).powi(2) + (0.4 - wrist[2]).powi(2))
                        .sqrt();
                best = best.min(d - 0.5);
            }
        }
        let shortfall = reach_shortfall_m(model, ws, &task);
        assert!(
            (shortfall - best).abs() < 0.01,
            "{position:?}: {shortfall} vs {best}"
        );
    }
}

#[test]
fn planner_options_out_of_range_are_rejected() {
    assert_eq!(
        errors_after(|d| {
            d.planner.time_budget_s = 4000.0;
            d.planner.a_max_m_s2 = -1.0;
            d.planner.samples_per_segment = 5;
            d.planner.singularity_margin = 2.0;
            d.planner.tipping_margin_n = -1.0;
            d.planner.max_iterations = 0;
        }),
        [
            "planner.time_budget_s: must be at most 3600 s",
            "planner.a_max_m_s2: must be positive",
            "planner.samples_per_segment: must be between 11 and 2001 (is 5)",
            "planner.singularity_margin: must be at most 1",
            "planner.tipping_margin_n: must not be negative",
            "planner.max_iterations: must be between 1 and 100000 (is 0)",
        ]
    );
    assert_eq!(
        errors_after(|d| d.planner.time_budget_s = 0.0),
        ["planner.time_budget_s: must be positive"]
    );
}

#[test]
fn the_benchmark_safe_distance_must_fit_the_workspace() {
    assert_eq!(
        errors_after(|d| d.planner.benchmark_safe_distance_m = Some(3.5)),
        [
            "planner.benchmark_safe_distance_m: must be at most half the smaller workspace extent (3 m)"
        ]
    );
    assert_eq!(
        errors_after(|d| d.planner.benchmark_safe_distance_m = Some(0.0)),
        ["planner.benchmark_safe_distance_m: must be positive"]
    );
    let job = Job::try_from(case3()).unwrap();
    let far = PlannerOptions::try_from(PlannerOptionsDoc {
        benchmark_safe_distance_m: Some(3.5),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(
        job.with_planner(far).unwrap_err().to_string(),
        "planner.benchmark_safe_distance_m: must be at most half the smaller workspace extent (3 m)"
    );
}

#[test]
fn every_broken_rule_is_reported_at_once() {
    let errs = errors_after(|d| {
        d.workspace.wall_height_m = -1.0;
        d.tasks[1].heading_rad = f64::NAN;
        d.planner.a_max_m_s2 = 0.0;
    });
    assert_eq!(
        errs,
        [
            "workspace.wall_height_m: must be positive",
            "tasks[1].heading_rad: must be finite",
            "planner.a_max_m_s2: must be positive",
        ]
    );
}

#[test]
fn malformed_json_names_the_path_line_and_column() {
    let limits = JobLimits::default();
    let json = serde_json::to_string_pretty(&case3()).unwrap();
    let bad = json.replacen("\"seed\": 0", "\"seeed\": 0", 1);
    match Job::from_json_str(&bad, &limits) {
        Err(JobError::Malformed { path, message, .. }) => {
            assert_eq!(path, "planner.seeed");
            assert!(message.contains("unknown field `seeed`"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let bad = json.replacen("-2.0,", "\"west\",", 1);
    match Job::from_json_str(&bad, &limits) {
        Err(JobError::Malformed { path, line, .. }) => {
            assert_eq!(path, "tasks[0].position_m[0]");
            assert!(line > 1);
        }
        other => panic!("{other:?}"),
    }
    match Job::from_json_str("{\"workspace\": {\n  \"x_min_m\": 1,,}", &limits) {
        Err(JobError::Syntax { line, column, .. }) => assert_eq!((line, column), (2, 16)),
        other => panic!("{other:?}"),
    }
    assert!(Job::from_json_str(&json, &limits).is_ok());
}

fn syntax_position(text: &str) -> (usize, usize) {
    match Job::from_json_str(text, &JobLimits::default()) {
        Err(JobError::Syntax { line, column, .. }) => (line, column),
        other => panic!("{text:?}: {other:?}"),
    }
}

fn shape_path(text: &str) -> String {
    match Job::from_json_str(text, &JobLimits::default()) {
        Err(JobError::Malformed { path, .. }) => path,
        other => panic!("{text:?}: {other:?}"),
    }
}

#[test]
fn text_that_is_not_json_is_a_syntax_error_whatever_came_before() {
    assert_eq!(syntax_position(""), (1, 0));
    assert_eq!(syntax_position("{"), (1, 1));
    assert_eq!(syntax_position("[1,2"), (1, 4));
    assert_eq!(syntax_position("{'workspace': 1}"), (1, 2));
    let json = serde_json::to_string(&case3()).unwrap();
    let trailing_comma = format!("{},}}", &json[..json.len() - 1]);
    assert!(matches!(
        Job::from_json_str(&trailing_comma, &JobLimits::default()),
        Err(JobError::Syntax { .. })
    ));
    syntax_position(&json[..json.len() / 2]);
    syntax_position(&format!("{json} trailing"));
    // An unknown field before the text ends early: still not JSON.
    syntax_position("{\"colour\": 1,");
}

#[test]
fn json_of_the_wrong_shape_names_the_field() {
    assert_eq!(shape_path("{}"), "workspace");
    assert_eq!(shape_path("42"), "$");
    assert_eq!(shape_path("null"), "$");
    let mut doc = serde_json::to_value(case3()).unwrap();
    doc["tasks"][0]
        .as_object_mut()
        .unwrap()
        .remove("heading_rad");
    assert_eq!(shape_path(&doc.to_string()), "tasks[0].heading_rad");
    let mut doc = serde_json::to_value(case3()).unwrap();
    doc["workspace"]["x_min_m"] = "west".into();
    assert_eq!(shape_path(&doc.to_string()), "workspace.x_min_m");
}

#[test]
fn a_valid_document_with_bad_values_is_invalid_not_malformed() {
    let mut doc = case3();
    doc.tasks[0].approach_distance_m = -0.1;
    let json = serde_json::to_string(&doc).unwrap();
    match Job::from_json_str(&json, &JobLimits::default()) {
        Err(JobError::Invalid(e)) => assert_eq!(
            e.to_string(),
            "tasks[0].approach_distance_m: must be positive"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn jobs_and_collision_worlds_can_be_shared_between_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Job>();
    shareable::<crate::collision::CollisionWorld>();
}

#[test]
fn stage_1_minimises_energy_by_default_only_under_a_takt_time() {
    // Durations allocated within the rule's cycle (the default): stage 1 on path length, as
    // with the rule's durations; within a takt time: on the energy of the stops.
    let plain = Job::from_document(case3(), &JobLimits::default()).unwrap();
    assert_eq!(
        plain.planner().durations(),
        crate::job::Durations::Allocated
    );
    assert_eq!(plain.planner().stage1_cost(), Stage1Cost::PathLength);
    assert_eq!(plain.planner().cycle_time_s(), None);
    assert_eq!(plain.planner().allocation_cycle_s(12.5), Some(12.5));
    let mut rule = case3();
    rule.planner.durations = crate::job::Durations::Rule;
    let rule = Job::from_document(rule, &JobLimits::default()).unwrap();
    assert_eq!(rule.planner().stage1_cost(), Stage1Cost::PathLength);
    assert_eq!(rule.planner().allocation_cycle_s(12.5), None);
    let mut doc = case3();
    doc.planner.cycle_time_s = Some(30.0);
    let takt = Job::from_document(doc.clone(), &JobLimits::default()).unwrap();
    assert_eq!(takt.planner().stage1_cost(), Stage1Cost::Energy);
    assert_eq!(takt.planner().cycle_time_s(), Some(30.0));
    assert_eq!(takt.planner().allocation_cycle_s(12.5), Some(30.0));
    // Stated explicitly, the cost is kept; the canonical document states the resolved one.
    doc.planner.stage1_cost = Some(Stage1Cost::PathLength);
    let kept = Job::from_document(doc, &JobLimits::default()).unwrap();
    assert_eq!(kept.planner().stage1_cost(), Stage1Cost::PathLength);
    assert_eq!(
        takt.document().planner.stage1_cost,
        Some(Stage1Cost::Energy)
    );
}

#[test]
fn a_takt_time_or_curve_outside_its_range_names_the_field() {
    for (edit, field) in [
        (
            Box::new(|d: &mut JobDocument| d.planner.cycle_time_s = Some(0.0))
                as Box<dyn FnOnce(&mut JobDocument)>,
            "planner.cycle_time_s",
        ),
        (
            Box::new(|d: &mut JobDocument| d.planner.cycle_time_s = Some(f64::NAN)),
            "planner.cycle_time_s",
        ),
        (
            Box::new(|d: &mut JobDocument| d.planner.cycle_time_s = Some(1e6)),
            "planner.cycle_time_s",
        ),
        (
            Box::new(|d: &mut JobDocument| d.planner.pareto_points = 51),
            "planner.pareto_points",
        ),
    ] {
        let errors = errors_after(edit);
        assert!(
            errors.iter().any(|e| e.starts_with(field)),
            "{field}: {errors:?}"
        );
    }
}

#[test]
fn the_fastest_plan_and_the_curve_need_every_motion_limit_of_the_robot() {
    let rule = "robot.limits: objective \"time\" needs every motion limit of the robot stated; \
                missing: platform_speed_m_s, platform_acceleration_m_s2, platform_yaw_rate_rad_s, \
                platform_yaw_acceleration_rad_s2, joint_velocity_rad_s, joint_torque_n_m";
    assert_eq!(
        errors_after(|d| d.planner.objective = crate::job::Objective::Time),
        [rule]
    );
    let curve = errors_after(|d| d.planner.pareto_points = 5);
    assert_eq!(curve.len(), 1);
    assert!(
        curve[0].starts_with("robot.limits: planner.pareto_points needs every motion limit"),
        "{curve:?}"
    );
    // One limit left out is named alone; with every limit stated both are accepted, and a
    // takt time needs none.
    let mut limits = crate::robot::realistic_limits();
    limits.platform_yaw_rate_rad_s = None;
    let partial = errors_after(|d| {
        d.planner.objective = crate::job::Objective::Time;
        d.robot = Some(crate::robot::RobotSpec {
            limits: limits.clone(),
            ..crate::robot::RobotSpec::vincitech()
        });
    });
    assert_eq!(partial.len(), 1);
    assert!(
        partial[0].ends_with("missing: platform_yaw_rate_rad_s"),
        "{partial:?}"
    );
    let stated = errors_after(|d| {
        d.planner.objective = crate::job::Objective::Time;
        d.planner.pareto_points = 5;
        d.robot = Some(crate::robot::RobotSpec {
            limits: crate::robot::realistic_limits(),
            ..crate::robot::RobotSpec::vincitech()
        });
    });
    assert!(stated.is_empty(), "{stated:?}");
    assert!(errors_after(|d| d.planner.cycle_time_s = Some(30.0)).is_empty());
}

#[test]
fn the_durations_are_allocated_by_default_and_an_unknown_choice_names_the_field() {
    let mut doc = serde_json::to_value(case3()).unwrap();
    let canonical = Job::from_json_str(&doc.to_string(), &JobLimits::default())
        .unwrap()
        .canonical_text();
    assert!(
        !canonical.contains("durations"),
        "the default is left out: {canonical}"
    );
    doc["planner"]["durations"] = "rule".into();
    let rule = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
    assert_eq!(rule.planner().durations(), crate::job::Durations::Rule);
    assert!(rule.canonical_text().contains(r#""durations":"rule""#));
    doc["planner"]["durations"] = "fast".into();
    assert_eq!(shape_path(&doc.to_string()), "planner.durations");
}
