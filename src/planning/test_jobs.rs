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
    let mut s = super::benchmark_segments(job, &rules, &job.collision_world()).unwrap();
    super::stretch_all(job, &mut s).unwrap();
    s
}
