//! Jobs and segments the planning module's unit tests share.

use crate::job::Job;
use crate::trajectory::Segment;

/// Thesis case `n` from `examples/`.
pub fn case(n: u32) -> Job {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    Job::from_json_str(&std::fs::read_to_string(path).unwrap(), &Default::default()).unwrap()
}

/// The benchmark planner's segments of `job`, stretched to the robot's limits.
pub fn benchmark_segments_of(job: &Job) -> Vec<Segment> {
    let rules = super::BenchmarkRules {
        clearance_m: job.required_clearance_m() + super::TIGHTNESS_M,
        ..Default::default()
    };
    let mut s = super::benchmark_segments(
        job,
        &rules,
        &job.collision_world(),
        &super::ReachMaps::default(),
    )
    .unwrap();
    super::stretch_all(job, &mut s).unwrap();
    s
}

/// A generated plant layout (tests/support/layouts.rs, seed 10) with its task 0.49 m
/// from the room's north-west corner, 0.83 m high: its stops keep the arm base closer to
/// the wrist than the thesis' arc (4.4) or reach back over the shoulder.
pub fn corner_task_job() -> Job {
    let doc = serde_json::json!({
        "workspace": {"x_min_m": 2.35, "x_max_m": 9.27, "y_min_m": 0.83, "y_max_m": 3.87,
                      "wall_height_m": 0.249, "wall_thickness_m": 0.138},
        "obstacles": [
            {"center_m": [8.0206, 3.5782], "size_m": [1.496, 0.526, 1.270], "yaw_rad": 0.0},
            {"center_m": [5.1359, 2.1823], "size_m": [0.3665, 0.3665, 1.430], "yaw_rad": 1.4664},
            {"center_m": [7.3169, 1.5485], "size_m": [0.6668, 0.6436, 0.794], "yaw_rad": 2.9435},
            {"center_m": [6.6856, 3.2992], "size_m": [0.3378, 0.3378, 1.323], "yaw_rad": 0.9863},
            {"center_m": [5.6497, 3.3276], "size_m": [0.3614, 0.6639, 0.756], "yaw_rad": 1.6255},
            {"center_m": [4.7799, 3.4229], "size_m": [0.5072, 0.4670, 0.243], "yaw_rad": 0.2595}
        ],
        "start": {"x_m": 6.3068, "y_m": 1.9727, "theta_rad": 4.4536},
        "tasks": [{"position_m": [2.8353, 3.8936, 0.8325], "heading_rad": 1.6351,
                   "approach_distance_m": 0.1454}],
        "planner": {"kind": "optimized", "max_iterations": 30}
    });
    Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
}
