//! The two-stage optimizer end to end on the thesis' obstacle cases, with a reduced budget:
//! feasible, saving against the benchmark, deterministic across thread counts.

use mmplan::cli::plan::{InitialChoice, Overrides, parse_job_with};
use mmplan::job::{Job, PlannerKind};
use mmplan::planning::{PlanControl, plan_optimized};

fn load(case: u32, max_iterations: u32, initial: InitialChoice) -> Job {
    let path = format!(
        "{}/examples/thesis-case{case}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["max_iterations"] = max_iterations.into();
    let overrides = Overrides {
        planner: Some(PlannerKind::Optimized),
        seed: Some(7),
        initial: Some(initial),
    };
    parse_job_with(&doc.to_string(), &overrides).unwrap()
}

#[test]
fn an_obstacle_case_is_planned_feasibly_and_saves_energy_against_the_benchmark() {
    let job = load(3, 60, InitialChoice::Fixed);
    let out = plan_optimized(&job, crate::shared_maps::control()).unwrap();
    let plan = &out.plan;
    assert!(plan.feasible, "{}", plan.feasibility.describe());
    let report = plan.optimization.as_ref().unwrap();
    let saving = report.saving.unwrap();
    assert!(saving > 0.2, "saving {saving}");
    assert_eq!(report.segments.len(), plan.segments.len());
    // Every segment's energy respects its physical lower bound.
    for s in &plan.segments {
        assert!(s.energy.total_j() + 1e-9 >= s.lower_bound_j, "{s:?}");
    }
    assert!(!out.history.stage1.is_empty());
    assert_eq!(out.history.segments.len(), plan.segments.len());
    // The summary carries the benchmark's energy and the saving.
    let summary = plan.summary();
    assert_eq!(summary.saving, Some(saving));
}

#[test]
fn the_same_job_and_seed_give_a_bit_identical_plan_with_one_or_two_threads() {
    // At the thesis' durations, and under a takt time with its energy–cycle-time curve.
    let takt = {
        let path = format!("{}/examples/thesis-case6.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["max_iterations"] = 15.into();
        doc["planner"]["cycle_time_s"] = 26.22.into();
        doc["planner"]["pareto_points"] = 3.into();
        let doc = crate::common::with_realistic_limits(doc);
        Job::from_json_str(&doc.to_string(), &mmplan::job::JobLimits::default()).unwrap()
    };
    for job in [load(6, 30, InitialChoice::Random), takt] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut plan = pool
                .install(|| plan_optimized(&job, crate::shared_maps::control()).unwrap())
                .plan;
            plan.optimization = plan.optimization.map(|o| o.without_times());
            serde_json::to_string(&plan).unwrap()
        };
        let one = run(1);
        let two = run(2);
        assert!(one == two, "plans differ between 1 and 2 threads");
    }
}

#[test]
fn cancellation_stops_the_optimizer() {
    let job = load(2, 400, InitialChoice::Fixed);
    let token = mmplan::optimize::CancelToken::new();
    token.cancel(mmplan::optimize::CancelReason::User);
    let control = PlanControl {
        cancel: Some(&token),
        progress: None,
        clock: None,
        reach: Some(crate::shared_maps::maps()),
    };
    let err = plan_optimized(&job, control).unwrap_err();
    assert_eq!(err, mmplan::planning::PlanError::Cancelled);
}
