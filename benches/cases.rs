//! The optimizer on the six thesis cases with 1 and 2 worker threads — wall time, evaluations
//! per second per stage, final energy: `cargo bench --bench cases -- [OPTIONS]` (`-- --help`
//! lists them). Run it on a quiet machine; cargo builds it with the bench profile (release
//! settings) and runs it in the package root, where `examples/` holds the cases.

use clap::Parser;
use mmplan::cli::plan::{InitialChoice, Overrides, parse_job_with};
use mmplan::job::PlannerKind;
use mmplan::planning::PlanControl;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Options of the benchmark.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "cases",
    about = "Benchmark the optimizer on the six cases with 1 and 2 threads"
)]
struct BenchArgs {
    /// Folder holding thesis-case1.json … thesis-case6.json.
    #[arg(long, default_value = "examples")]
    cases: PathBuf,
    /// Thread counts to compare.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Cases to run (default: all six, each with the optimized planner).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6")]
    case: Vec<u32>,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    bench: bool,
}

/// Run the benchmark and render its table.
fn bench(args: &BenchArgs) -> Result<String, String> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | threads | wall [s] | stage 1 evals/s | stage 2 evals/s | energy [J] | saving |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let mut walls: Vec<(u32, usize, f64)> = Vec::new();
    for &case in &args.case {
        let path = args.cases.join(format!("thesis-case{case}.json"));
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let overrides = Overrides {
            planner: Some(PlannerKind::Optimized),
            seed: None,
            initial: Some(InitialChoice::Fixed),
        };
        let job = parse_job_with(&text, &overrides)?;
        for &threads in &args.threads {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| e.to_string())?;
            let t0 = Instant::now();
            let out = pool
                .install(|| mmplan::planning::plan(&job, PlanControl::default()))
                .map_err(|e| format!("case {case}: {e}"))?;
            let wall = t0.elapsed().as_secs_f64();
            let r = out
                .plan
                .optimization
                .as_ref()
                .ok_or("no optimization report")?;
            let s1 = r.stage1.evaluations as f64 / r.stage1_wall_time_s.max(1e-9);
            let s2 =
                r.stage2_evaluations() as f64 / (r.wall_time_s - r.stage1_wall_time_s).max(1e-9);
            let _ = writeln!(
                s,
                "| {case} | {threads} | {wall:.2} | {s1:.0} | {s2:.0} | {:.2} | {} |",
                out.plan.energy.total_j(),
                r.saving
                    .map_or("—".into(), |x| format!("{:.1} %", 100.0 * x))
            );
            walls.push((case, threads, wall));
        }
    }
    let _ = writeln!(s);
    for &case in &args.case {
        let w = |n: usize| walls.iter().find(|x| x.0 == case && x.1 == n).map(|x| x.2);
        if let (Some(a), Some(b)) = (w(1), w(2)) {
            let _ = writeln!(s, "case {case}: speed-up 1 → 2 threads {:.2}×", a / b);
        }
    }
    Ok(s)
}

fn main() -> ExitCode {
    match bench(&BenchArgs::parse()) {
        Ok(table) => {
            print!("{table}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("cases benchmark: {e}");
            ExitCode::from(2)
        }
    }
}
