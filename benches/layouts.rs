//! The optimizer with its default options on the generated plant layouts of
//! tests/support/layouts.rs: `cargo bench --bench layouts -- [--jobs N] [--threads N]`.
//!
//! Prints how many layouts were planned against how many the reference search finds
//! solvable, the clearance of the planned trajectories, how many jobs have a benchmark plan
//! to compare with, the energy saving against it, and the wall time per job.

#[path = "../tests/support/layouts.rs"]
#[allow(dead_code)]
mod layouts;

#[path = "../tests/support/shared_maps.rs"]
mod shared_maps;
use clap::Parser;
use layouts::{CLEARANCE_M, PLANNER_HAS_CLEARANCE_OPTION, ReferenceSearch, layout};
use mmplan::planning::PlanResult;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "layouts",
    about = "Plan the generated plant layouts with the default optimizer options"
)]
struct BenchArgs {
    /// Layouts to plan (seeds 0..N).
    #[arg(long, default_value_t = 200)]
    jobs: u64,
    /// Worker threads of the pool the jobs run on.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

/// What became of one layout.
struct Row {
    seed: u64,
    solvable: bool,
    /// Whether a task has reference stops, none of them reachable from the start.
    unreachable: bool,
    wall_s: f64,
    result: Result<PlanResult, String>,
    /// Smallest distance of the robot to the world over the samples [m].
    clearance_m: Option<f64>,
}

fn run(seed: u64) -> Row {
    // The default options: the optimizer, 400 iterations, a 60 s budget.
    let job = layout(seed).job(serde_json::json!({}));
    let reference = ReferenceSearch::new(&job).job_stops(&job);
    let solvable = reference.is_ok();
    let unreachable = reference.is_err_and(|u| u.stop_exists);
    let t0 = Instant::now();
    let result = mmplan::planning::plan(&job, shared_maps::control()).map_err(|e| e.to_string());
    let wall_s = t0.elapsed().as_secs_f64();
    let clearance_m = result
        .as_ref()
        .ok()
        .filter(|r| r.plan.feasible)
        .and_then(|r| r.plan.feasibility.min_clearance_m);
    Row {
        seed,
        solvable,
        unreachable,
        wall_s,
        result,
        clearance_m,
    }
}

/// `p`-quantile (nearest rank) of sorted `v`.
fn quantile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}

fn distribution(mut v: Vec<f64>, scale: f64, unit: &str) -> String {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return "none".into();
    }
    format!(
        "n {}, min {:.2}, p5 {:.2}, median {:.2}, p95 {:.2}, max {:.2} {unit}",
        v.len(),
        scale * v[0],
        scale * quantile(&v, 0.05),
        scale * quantile(&v, 0.5),
        scale * quantile(&v, 0.95),
        scale * v[v.len() - 1]
    )
}

/// The reason without its numbers and task indices, to group reasons by.
fn reason_group(reason: &str) -> String {
    let mut head = String::new();
    let mut digits = false;
    for c in reason.chars() {
        let d = c.is_ascii_digit() || (digits && c == '.');
        if !(d && digits) {
            head.push(if d { '#' } else { c });
        }
        digits = d;
    }
    head
}

fn bench(args: &BenchArgs) -> Result<String, String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let done = std::sync::atomic::AtomicU64::new(0);
    let rows: Vec<Row> = pool.install(|| {
        (0..args.jobs)
            .into_par_iter()
            .map(|seed| {
                let row = run(seed);
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if n.is_multiple_of(20) {
                    eprintln!(
                        "{n} of {} jobs after {:.0} s",
                        args.jobs,
                        t0.elapsed().as_secs_f64()
                    );
                }
                row
            })
            .collect()
    });
    let total_s = t0.elapsed().as_secs_f64();
    let feasible = |r: &Row| r.result.as_ref().is_ok_and(|r| r.plan.feasible);
    let solvable = rows.iter().filter(|r| r.solvable).count();
    let planned_solvable = rows.iter().filter(|r| r.solvable && feasible(r)).count();
    let planned_other = rows.iter().filter(|r| !r.solvable && feasible(r)).count();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "layouts: {} jobs on {} threads, {total_s:.1} s; planner.clearance_m {}",
        args.jobs,
        args.threads,
        if PLANNER_HAS_CLEARANCE_OPTION {
            format!("{CLEARANCE_M} m")
        } else {
            "not supported (planned without)".into()
        }
    );
    let _ = writeln!(
        s,
        "planned / solvable: {planned_solvable} / {solvable} ({:.1} %); planned without a \
         reference stop for every task: {planned_other} of {}",
        100.0 * planned_solvable as f64 / solvable.max(1) as f64,
        rows.len() - solvable
    );
    let unreachable: Vec<u64> = rows
        .iter()
        .filter(|r| r.unreachable)
        .map(|r| r.seed)
        .collect();
    let _ = writeln!(
        s,
        "unsolvable: {} (a task without a valid stop: {}; with valid stops, none reachable \
         from the start: {} {unreachable:?})",
        rows.len() - solvable,
        rows.len() - solvable - unreachable.len(),
        unreachable.len()
    );
    let _ = writeln!(
        s,
        "certified clearance (the plans' lower bound over continuous time, capped at 500 mm): \
         {}",
        distribution(
            rows.iter().filter_map(|r| r.clearance_m).collect(),
            1000.0,
            "mm"
        )
    );
    let ok: Vec<&PlanResult> = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .filter(|r| r.plan.feasible)
        .collect();
    let _ = writeln!(
        s,
        "with a benchmark plan: {} of {} planned",
        ok.iter().filter(|r| r.benchmark.is_some()).count(),
        ok.len()
    );
    let mut refusals: std::collections::BTreeMap<String, Vec<u64>> = Default::default();
    for r in &rows {
        if let Ok(p) = &r.result
            && p.plan.feasible
            && p.benchmark.is_none()
        {
            let why = p
                .plan
                .optimization
                .as_ref()
                .and_then(|o| o.benchmark_unavailable.as_deref())
                .unwrap_or("no reason given");
            refusals.entry(reason_group(why)).or_default().push(r.seed);
        }
    }
    for (why, seeds) in &refusals {
        let _ = writeln!(s, "  no benchmark plan ({}): {why}: {seeds:?}", seeds.len());
    }
    let _ = writeln!(
        s,
        "saving against the benchmark: {}",
        distribution(
            ok.iter()
                .filter_map(|r| r.benchmark_comparison())
                .map(|c| c.saving)
                .collect(),
            100.0,
            "%"
        )
    );
    let above: Vec<String> = rows
        .iter()
        .filter_map(|r| {
            let c = r.result.as_ref().ok()?.benchmark_comparison()?;
            (c.saving < 0.0).then(|| {
                format!(
                    "seed {} {:.2} J against {:.2} J",
                    r.seed, c.plan_j, c.benchmark_j
                )
            })
        })
        .collect();
    if !above.is_empty() {
        let _ = writeln!(
            s,
            "  more energy than the benchmark plan ({}): {}",
            above.len(),
            above.join(", ")
        );
    }
    let mut walls: Vec<f64> = rows.iter().map(|r| r.wall_s).collect();
    walls.sort_by(f64::total_cmp);
    let _ = writeln!(
        s,
        "wall time per job: median {:.2} s, p95 {:.2} s, max {:.2} s",
        quantile(&walls, 0.5),
        quantile(&walls, 0.95),
        walls.last().copied().unwrap_or(f64::NAN)
    );
    for r in rows.iter().filter(|r| r.solvable && !feasible(r)) {
        let why = match &r.result {
            Ok(p) => p.plan.feasibility.describe(),
            Err(e) => e.clone(),
        };
        let _ = writeln!(s, "  not planned: seed {}: {why}", r.seed);
    }
    Ok(s)
}

fn main() -> ExitCode {
    match bench(&BenchArgs::parse()) {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("layouts benchmark: {e}");
            ExitCode::from(2)
        }
    }
}
