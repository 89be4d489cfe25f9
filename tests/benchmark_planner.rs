//! The benchmark planner (5.1) on the thesis' cases: feasibility, and agreement with
//! Tables 5.4–5.5 where the benchmark is the yardstick of every saving.

use mmplan::cli::plan::parse_job_with_overrides;
use mmplan::job::{Job, PlannerKind};
use mmplan::planning::plan_benchmark;

fn load(case: u32) -> Job {
    let path = format!(
        "{}/examples/thesis-case{case}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap();
    parse_job_with_overrides(&text, Some(PlannerKind::Benchmark), None).unwrap()
}

#[test]
fn the_benchmark_plan_of_case_1_is_feasible_and_matches_table_5_4() {
    let plan = plan_benchmark(&load(1)).unwrap();
    assert!(plan.feasible, "{}", plan.feasibility.describe());
    // Table 5.5: 10.117 J per metre of wheel path (pure translations, a_max = 3 m/s²).
    let ratio = plan.energy.platform_j / plan.wheel_path_m;
    assert!((ratio - 10.1).abs() <= 0.3, "platform J/m = {ratio}");
    // Table 5.4: wheel path 33.51 m (±10 %), total energy 398.59 J (±15 %).
    assert!(
        (plan.wheel_path_m / 33.51 - 1.0).abs() <= 0.10,
        "wheel path {} m",
        plan.wheel_path_m
    );
    let total = plan.energy.total_j();
    assert!((total / 398.59 - 1.0).abs() <= 0.15, "total {total} J");
}

#[test]
fn the_benchmark_plan_of_case_4_is_feasible_and_matches_table_5_4() {
    let plan = plan_benchmark(&load(4)).unwrap();
    assert!(plan.feasible, "{}", plan.feasibility.describe());
    assert!(
        (plan.wheel_path_m / 45.17 - 1.0).abs() <= 0.10,
        "wheel path {} m",
        plan.wheel_path_m
    );
    let total = plan.energy.total_j();
    assert!((total / 512.85 - 1.0).abs() <= 0.15, "total {total} J");
}

#[test]
fn every_thesis_case_parses_and_its_benchmark_plan_is_feasible() {
    for case in 1..=6 {
        let plan = plan_benchmark(&load(case)).unwrap();
        assert!(
            plan.feasible,
            "case {case}: {}",
            plan.feasibility.describe()
        );
        // Segments tile the timeline and every sample time increases.
        assert!(
            plan.samples.windows(2).all(|w| w[1].t_s > w[0].t_s),
            "case {case}"
        );
        assert!(
            plan.samples
                .iter()
                .all(|s| s.power_arm_w.is_finite() && s.power_platform_w.is_finite())
        );
    }
}

#[test]
fn the_same_job_gives_a_bit_identical_plan() {
    let a = serde_json::to_string(&plan_benchmark(&load(4)).unwrap()).unwrap();
    let b = serde_json::to_string(&plan_benchmark(&load(4)).unwrap()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn an_obstacle_on_the_safe_line_is_driven_around() {
    // Case 1 with a box on the safe line between tasks 1 and 2: the straight move of the
    // thesis' rule would run into it, so the benchmark routes the platform around it and
    // keeps the rule everywhere else.
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let free = plan_benchmark(&load(1)).unwrap();
    doc["obstacles"] = serde_json::json!([{"center_m": [-0.6, 3.8], "size_m": [0.2, 0.2, 0.2]}]);
    let job =
        parse_job_with_overrides(&doc.to_string(), Some(PlannerKind::Benchmark), None).unwrap();
    let plan = plan_benchmark(&job).unwrap();
    assert!(plan.feasible, "{}", plan.feasibility.describe());
    let moves = |p: &mmplan::planning::Plan, task: usize| {
        p.segments
            .iter()
            .filter(|s| s.task == task && s.kind == mmplan::trajectory::SegmentKind::PlatformMove)
            .count()
    };
    assert!(
        moves(&plan, 1) > moves(&free, 1),
        "the move to task 2 is routed"
    );
    assert_eq!(moves(&plan, 0), moves(&free, 0));
    assert_eq!(plan.stops, free.stops, "the stops are the rule's");
    assert!(plan.centre_path_m > free.centre_path_m);
}
