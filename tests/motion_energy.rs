//! The energy a plan reports is that of its motion, not of its sampling: every planner mode
//! — the benchmark, the optimizer, a takt at the benchmark's own cycle time, the fastest
//! plan — with and without a realistic limit set, on the six thesis cases, reports the same
//! energy at 101 and at 1001 samples per segment, the energy recomputed from its motion
//! sampled at 1000 Hz (Newton–Euler at each sample, |power| integrated) is the plan's, and no
//! segment draws less than its physical lower bound. Where the benchmark plan is feasible within the cycle time, so is
//! every mode's plan.

use crate::common::{realistic_jerk_limits, realistic_limits, with_realistic_limits};
use mmplan::job::{Job, JobLimits};
use mmplan::planning::{Plan, SampleRate, plan, sample_at_rate};
use serde_json::Value;

/// Thesis case `n` with the robot's limits (`None`: the built-in robot, unbounded).
fn case(n: u32, limits: Option<&Value>) -> Value {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    match limits {
        Some(limits) => {
            let mut doc = with_realistic_limits(doc);
            doc["robot"]["limits"] = limits.clone();
            doc
        }
        None => doc,
    }
}

fn run(doc: &Value) -> Plan {
    run_job(doc).1
}

fn run_job(doc: &Value) -> (Job, Plan) {
    let job = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
    let plan = plan(&job, crate::shared_maps::control())
        .unwrap_or_else(|e| panic!("{e}"))
        .plan;
    (job, plan)
}

/// The energy of the plan's motion sampled at 1000 Hz from its continuous form: the
/// samples' power drawn (Newton–Euler at each, every term in absolute value) integrated by
/// the trapezoidal rule [J].
fn energy_at_1000_hz(job: &Job, p: &Plan) -> f64 {
    let rate = SampleRate::new(1000.0).unwrap();
    let samples = sample_at_rate(job.robot(), p, rate).unwrap();
    samples
        .windows(2)
        .map(|w| {
            let power = |s: &mmplan::trajectory::Sample| s.power_arm_w + s.power_platform_w;
            0.5 * (power(&w[0]) + power(&w[1])) * (w[1].t_s - w[0].t_s)
        })
        .sum()
}

/// The mode's document: `kind` with `iterations`, and a takt or the time objective.
#[derive(Clone, Copy, Debug)]
enum Mode {
    Benchmark,
    Optimized,
    /// At the cycle time of the benchmark plan of the same job.
    Takt,
    Fastest,
}

fn with_mode(mut doc: Value, mode: Mode, kind: &str, benchmark_s: f64) -> Value {
    doc["planner"]["kind"] = kind.into();
    doc["planner"]["max_iterations"] = 8.into();
    // The iteration caps end the searches, not the time budget (a 1001-sample job runs for
    // about a minute in a test build on a busy host): the same plan whatever the load.
    doc["planner"]["time_budget_s"] = 3600.into();
    match mode {
        Mode::Benchmark | Mode::Optimized => {}
        Mode::Takt => doc["planner"]["cycle_time_s"] = benchmark_s.into(),
        Mode::Fastest => doc["planner"]["objective"] = "time".into(),
    }
    doc
}

/// The plan of `doc` at 101 and at 1001 samples per segment: feasible, the same energy to
/// 0.2 %, and every segment at or above its lower bound.
fn same_energy_at_both_sample_counts(doc: &Value, what: &str) {
    let mut plans = Vec::new();
    for n in [101, 1001] {
        let mut d = doc.clone();
        d["planner"]["samples_per_segment"] = n.into();
        let (job, p) = run_job(&d);
        if n == 101 {
            let (plan_j, sampled_j) = (p.energy.total_j(), energy_at_1000_hz(&job, &p));
            assert!(
                (plan_j - sampled_j).abs() <= 2e-3 * plan_j,
                "{what}: the plan reports {plan_j} J, its motion at 1000 Hz draws {sampled_j} J"
            );
        }
        assert!(p.feasible, "{what} at {n}: {}", p.feasibility.describe());
        let cut = p.optimization.as_ref().and_then(|o| o.truncated.as_ref());
        assert!(cut.is_none(), "{what} at {n}: cut short: {cut:?}");
        for (k, s) in p.segments.iter().enumerate() {
            let e = s.energy.total_j();
            assert!(
                e >= s.lower_bound_j * (1.0 - 1e-6) - 1e-9,
                "{what} at {n}: segments[{k}] {:?} draws {e} J below its bound {} J",
                s.kind,
                s.lower_bound_j
            );
        }
        plans.push(p);
    }
    let (e101, e1001) = (plans[0].energy.total_j(), plans[1].energy.total_j());
    assert!(
        (e101 - e1001).abs() <= 2e-3 * e1001,
        "{what}: {e101} J at 101 samples, {e1001} J at 1001"
    );
}

/// The jerk of the plan's motion at 1000 Hz from its continuous form, as the finite
/// differences of its accelerations (each the mean jerk over 1 ms, so at most the largest
/// jerk there): within the robot's jerk limits everywhere, segment ends included, and the
/// accelerations 0 where the plan starts and ends at rest.
fn jerk_within_limits_at_1000_hz(job: &Job, p: &Plan, what: &str) {
    let limits = job.robot().limits;
    let rate = SampleRate::new(1000.0).unwrap();
    let samples = sample_at_rate(job.robot(), p, rate).unwrap();
    for s in [&samples[0], samples.last().unwrap()] {
        let a = s.qdd.abs().max().max(s.platform_acceleration.abs().max());
        assert!(
            a < 1e-6,
            "{what}: acceleration {a} at rest at t = {}",
            s.t_s
        );
    }
    let mut worst = (0.0f64, String::new());
    for w in samples.windows(2) {
        let dt = w[1].t_s - w[0].t_s;
        let platform = (w[1].platform_acceleration - w[0].platform_acceleration)
            .xy()
            .norm()
            / dt;
        let mut ratios = vec![(platform / limits.platform_jerk_m_s3, "platform".to_string())];
        for i in 0..6 {
            let jerk = (w[1].qdd[i] - w[0].qdd[i]).abs() / dt;
            ratios.push((
                jerk / limits.joint_jerk_rad_s3[i],
                format!("joint {}", i + 1),
            ));
        }
        for (r, name) in ratios {
            if r > worst.0 {
                worst = (r, format!("{name} at t = {:.4} s", w[1].t_s));
            }
        }
    }
    assert!(
        worst.0 <= 1.0 + 1e-6,
        "{what}: jerk at {:.4} of its limit, {}",
        worst.0,
        worst.1
    );
}

fn check_case(n: u32, limits: Option<&Value>, modes: &[(Mode, &str)]) {
    let base = case(n, limits);
    let benchmark_s = run(&with_mode(base.clone(), Mode::Benchmark, "benchmark", 0.0)).duration_s;
    for &(mode, kind) in modes {
        if matches!(mode, Mode::Fastest) && limits.is_none() {
            continue;
        }
        let what = format!(
            "case {n} {mode:?} {kind} {}",
            if limits.is_some() {
                "with limits"
            } else {
                "without limits"
            }
        );
        let doc = with_mode(base.clone(), mode, kind, benchmark_s);
        same_energy_at_both_sample_counts(&doc, &what);
        if limits.is_some_and(|l| l.get("joint_jerk_rad_s3").is_some()) {
            let (job, p) = run_job(&doc);
            jerk_within_limits_at_1000_hz(&job, &p, &what);
        }
    }
}

/// The benchmark planner in every mode, on all six cases, with and without limits.
#[test]
fn the_benchmark_planner_reports_the_energy_of_its_motion_in_every_mode() {
    let limits = realistic_limits();
    let modes = [
        (Mode::Benchmark, "benchmark"),
        (Mode::Takt, "benchmark"),
        (Mode::Fastest, "benchmark"),
    ];
    for n in 1..=6 {
        check_case(n, None, &modes);
        check_case(n, Some(&limits), &modes);
    }
}

/// The optimizer in every mode on a case of each layout, with and without limits.
#[test]
fn the_optimizer_reports_the_energy_of_its_motion_in_every_mode() {
    let limits = realistic_limits();
    let modes = [
        (Mode::Optimized, "optimized"),
        (Mode::Takt, "optimized"),
        (Mode::Fastest, "optimized"),
    ];
    for n in [2, 4] {
        check_case(n, None, &modes);
        check_case(n, Some(&limits), &modes);
    }
}

/// Under jerk limits, every mode of both planners gives a feasible plan whose jerk keeps the
/// limits between its samples and whose accelerations are continuous.
#[test]
fn jerk_limited_plans_keep_their_jerk_limits_between_samples_in_every_mode() {
    let limits = realistic_jerk_limits();
    let benchmark = [
        (Mode::Benchmark, "benchmark"),
        (Mode::Takt, "benchmark"),
        (Mode::Fastest, "benchmark"),
    ];
    for n in 1..=6 {
        check_case(n, Some(&limits), &benchmark);
    }
    let optimized = [
        (Mode::Optimized, "optimized"),
        (Mode::Takt, "optimized"),
        (Mode::Fastest, "optimized"),
    ];
    for n in [2, 4] {
        check_case(n, Some(&limits), &optimized);
    }
}
