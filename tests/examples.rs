//! The six thesis cases of Section 5.2 in `examples/` parse and validate into jobs with the
//! tasks of Tables 5.1–5.2, the obstacles of Table 5.3 and the planner kind of each case.

use mmplan::job::{Job, JobLimits, PlannerKind};
use mmplan::kinematics::forward_kinematics;
use std::f64::consts::FRAC_PI_2;

fn load(case: usize) -> Job {
    let path = format!(
        "{}/examples/thesis-case{case}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let json = std::fs::read_to_string(&path).unwrap();
    Job::from_json_str(&json, &JobLimits::default()).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn all_six_thesis_cases_parse_into_jobs() {
    for case in 1..=6 {
        let job = load(case);
        let ws = job.workspace();
        assert_eq!(
            (ws.x_min_m(), ws.x_max_m(), ws.y_min_m(), ws.y_max_m()),
            (-3.0, 3.0, -1.0, 5.0)
        );
        assert_eq!(ws.wall_height_m(), 0.5);
        let expected_kind = if case == 1 || case == 4 {
            PlannerKind::Benchmark
        } else {
            PlannerKind::Optimized
        };
        assert_eq!(job.planner().kind(), expected_kind, "case {case}");
        let start_x = if case <= 3 { -2.25 } else { -0.5 };
        assert_eq!(job.start_platform().as_slice(), &[start_x, 3.0, FRAC_PI_2]);
        assert_eq!(job.tasks().len(), if case <= 3 { 3 } else { 4 });
        let obstacles: Vec<[f64; 2]> = job
            .obstacles()
            .iter()
            .map(|o| [o.center_xy_m().x, o.center_xy_m().y])
            .collect();
        let expected: &[[f64; 2]] = match case {
            3 => &[[-1.0, 4.5], [1.0, 4.5]],
            6 => &[[1.0, 4.5], [2.5, 2.0]],
            _ => &[],
        };
        assert_eq!(obstacles, expected, "case {case}");
    }
}

#[test]
fn the_task_tables_are_transcribed_exactly() {
    let table_5_1 = [
        [-2.0, 5.05, 0.7, FRAC_PI_2],
        [0.0, 5.15, 0.7, FRAC_PI_2],
        [2.0, 5.05, 0.79, FRAC_PI_2],
    ];
    let table_5_2 = [
        [0.0, 5.05, 0.7, FRAC_PI_2],
        [2.0, 5.15, 0.7, FRAC_PI_2],
        [3.05, 3.0, 0.79, 0.0],
        [3.05, 1.0, 0.74, 0.0],
    ];
    for case in 1..=6 {
        let job = load(case);
        let table: &[[f64; 4]] = if case <= 3 { &table_5_1 } else { &table_5_2 };
        for (task, row) in job.tasks().iter().zip(table) {
            let p = task.position_m();
            assert_eq!([p.x, p.y, p.z, task.heading_rad()], *row, "case {case}");
            assert_eq!(task.approach_distance_m(), 0.1);
        }
    }
}

#[test]
fn every_case_starts_collision_free_in_the_rest_pose() {
    for case in 1..=6 {
        let job = load(case);
        let model = job.robot();
        let world = job.collision_world();
        let mut data = model.create_data();
        forward_kinematics(model, &mut data, &job.start_platform(), &model.q_rest);
        let p = world.robot_penetration(model, &data);
        assert!(p.is_clear(), "case {case}: {p:?}");
    }
}
