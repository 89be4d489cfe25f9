//! Real plans for the tests that check what is drawn or exported from them: the benchmark plan
//! of thesis case 1 and the job of an optimized case 3 plan (20 iterations, seed 7, the thesis'
//! fixed initial solution).

use mmplan::cli::plan::{InitialChoice, Overrides, parse_job_with, parse_job_with_overrides};
use mmplan::job::{Job, PlannerKind};
use mmplan::planning::{Plan, plan_benchmark};

/// The text of `examples/thesis-case{case}.json`.
pub fn case_text(case: u32) -> String {
    let path = format!(
        "{}/examples/thesis-case{case}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(path).unwrap()
}

/// Thesis case 1 with the benchmark planner, and its plan.
pub fn benchmark_case_1() -> (Job, Plan) {
    let job = parse_job_with_overrides(&case_text(1), Some(PlannerKind::Benchmark), None).unwrap();
    let plan = plan_benchmark(&job).unwrap();
    (job, plan)
}

/// Thesis case 3 for the optimizer with a small budget (20 iterations), seed 7.
pub fn optimized_case_3_job() -> Job {
    let mut doc: serde_json::Value = serde_json::from_str(&case_text(3)).unwrap();
    doc["planner"]["max_iterations"] = 20.into();
    let overrides = Overrides {
        planner: Some(PlannerKind::Optimized),
        seed: Some(7),
        initial: Some(InitialChoice::Fixed),
    };
    parse_job_with(&doc.to_string(), &overrides).unwrap()
}
