//! Planning within a takt time and for the shortest cycle, end to end through the planner
//! entry point: the takt is kept, the energy is lower than at the thesis' durations, the
//! fastest plan is far shorter than the benchmark, a takt below it fails naming it, and the
//! energy–cycle-time curve is stored with the plan.

use crate::common::with_realistic_limits;
use mmplan::job::{Job, JobLimits};
use mmplan::planning::{Plan, PlanError, plan};
use serde_json::Value;

fn case(n: u32, kind: &str, iterations: u32) -> Value {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = kind.into();
    doc["planner"]["max_iterations"] = iterations.into();
    doc
}

fn run(doc: &Value) -> Result<Plan, PlanError> {
    let job = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
    plan(&job, crate::shared_maps::control()).map(|r| r.plan)
}

#[test]
fn at_the_benchmarks_cycle_time_the_optimizer_keeps_the_takt_and_draws_far_less() {
    let bench = run(&case(2, "benchmark", 1)).unwrap();
    let free = run(&case(2, "optimized", 30)).unwrap();
    let mut doc = case(2, "optimized", 30);
    doc["planner"]["cycle_time_s"] = bench.duration_s.into();
    let takt = run(&doc).unwrap();
    assert!(takt.feasible, "{}", takt.feasibility.describe());
    assert!(takt.duration_s <= bench.duration_s * (1.0 + 1e-9));
    let (e_bench, e_free, e_takt) = (
        bench.energy.total_j(),
        free.energy.total_j(),
        takt.energy.total_j(),
    );
    // The time the thesis' rule leaves unused is spent where it saves energy.
    assert!(e_takt < e_free, "{e_takt} J at the takt vs {e_free} J");
    assert!(
        e_takt < 0.4 * e_bench,
        "{e_takt} J vs the benchmark's {e_bench} J"
    );
    let saving = takt.optimization.as_ref().unwrap().saving.unwrap();
    assert!(saving > 0.6, "{saving}");
}

#[test]
fn the_fastest_plan_is_far_shorter_than_the_benchmark_and_a_shorter_takt_fails_naming_it() {
    let bench = run(&with_realistic_limits(case(1, "benchmark", 1))).unwrap();
    let mut doc = with_realistic_limits(case(1, "optimized", 20));
    doc["planner"]["objective"] = "time".into();
    let fast = run(&doc).unwrap();
    assert!(fast.feasible, "{}", fast.feasibility.describe());
    assert!(
        fast.duration_s <= 0.7 * bench.duration_s,
        "{} s vs {} s",
        fast.duration_s,
        bench.duration_s
    );
    // The same for a benchmark job: its paths, time-optimal.
    let mut bench_fast = with_realistic_limits(case(1, "benchmark", 1));
    bench_fast["planner"]["objective"] = "time".into();
    let bf = run(&bench_fast).unwrap();
    assert!(bf.feasible, "{}", bf.feasibility.describe());
    assert!(bf.duration_s < bench.duration_s);
    // Energy mode with a takt below the fastest: the failure names the fastest cycle.
    let mut short = with_realistic_limits(case(1, "optimized", 20));
    short["planner"]["cycle_time_s"] = (0.8 * fast.duration_s).into();
    match run(&short) {
        Err(PlanError::CycleTime {
            cycle_time_s,
            fastest_s,
        }) => {
            assert_eq!(cycle_time_s, 0.8 * fast.duration_s);
            assert!((fastest_s - fast.duration_s).abs() < 0.02 * fast.duration_s);
            let failure = PlanError::CycleTime {
                cycle_time_s,
                fastest_s,
            }
            .failure()
            .unwrap();
            let json = serde_json::to_value(&failure).unwrap();
            assert_eq!(json["type"], "cycle-time-too-short");
            assert_eq!(json["unit"], "s");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_energy_cycle_time_curve_is_stored_with_the_plan_and_never_rises() {
    let mut doc = with_realistic_limits(case(1, "benchmark", 1));
    doc["planner"]["pareto_points"] = 6.into();
    let plan = run(&doc).unwrap();
    let curve = plan.pareto.expect("a curve");
    assert_eq!(curve.points.len(), 6);
    assert!((curve.points[0].cycle_time_s - curve.fastest_cycle_s).abs() < 1e-9);
    for w in curve.points.windows(2) {
        assert!(w[1].cycle_time_s > w[0].cycle_time_s);
        assert!(w[1].energy_j <= w[0].energy_j + 1e-9, "{:?}", curve.points);
    }
    assert!(
        curve
            .points
            .iter()
            .all(|p| p.duration_s <= p.cycle_time_s * (1.0 + 1e-9))
    );
    assert_eq!(curve.plan_duration_s, plan.duration_s);
    // Without the option no curve is stored, and the plan is the thesis' (durations by rule).
    let plain = run(&case(1, "benchmark", 1)).unwrap();
    assert!(plain.pareto.is_none());
    assert!(
        serde_json::to_value(&plain)
            .unwrap()
            .get("pareto")
            .is_none()
    );
}
