//! `mmplan pareto JOB.json --points N`: plan a job and print its energy–cycle-time curve —
//! for takt times from the fastest cycle its paths allow upwards, the least energy found —
//! with the plan's own point and the benchmark's.

use super::plan::{InitialChoice, Overrides, PlannerChoice, parse_job_with};
use crate::job::MAX_PARETO_POINTS;
use crate::planning::{ParetoCurve, PlanControl, plan};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `mmplan pareto`.
#[derive(Debug, Clone, clap::Args)]
pub struct ParetoArgs {
    /// The job document (JSON).
    pub job: PathBuf,
    /// Points of the curve, 2 to 50.
    #[arg(long, default_value_t = 10)]
    pub points: u32,
    /// Override the job's planner.
    #[arg(long, value_enum)]
    pub planner: Option<PlannerChoice>,
    /// Override the job's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the optimizer's initial solution.
    #[arg(long, value_enum)]
    pub initial: Option<InitialChoice>,
    /// Print the curve as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The curve as a table.
pub fn render(curve: &ParetoCurve) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:>10} {:>12} {:>11}",
        "takt [s]", "duration [s]", "energy [J]"
    );
    for p in &curve.points {
        let _ = writeln!(
            out,
            "{:>10.3} {:>12.3} {:>11.2}",
            p.cycle_time_s, p.duration_s, p.energy_j
        );
    }
    let _ = writeln!(out, "fastest cycle: {:.3} s", curve.fastest_cycle_s);
    let _ = writeln!(
        out,
        "plan: {:.3} s, {:.2} J",
        curve.plan_duration_s, curve.plan_energy_j
    );
    if let (Some(d), Some(e)) = (curve.benchmark_duration_s, curve.benchmark_energy_j) {
        let _ = writeln!(out, "benchmark: {d:.3} s, {e:.2} J");
    }
    out
}

/// Run `mmplan pareto`; errors are one line.
pub fn run(args: &ParetoArgs) -> Result<(), String> {
    if !(2..=MAX_PARETO_POINTS).contains(&args.points) {
        return Err(format!(
            "--points: must be between 2 and {MAX_PARETO_POINTS}"
        ));
    }
    let name = args.job.display();
    let text = std::fs::read_to_string(&args.job).map_err(|e| format!("{name}: {e}"))?;
    let mut doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{name}: {e}"))?;
    let Some(object) = doc.as_object_mut() else {
        return Err(format!("{name}: the job document must be a JSON object"));
    };
    let planner = object
        .entry("planner")
        .or_insert_with(|| serde_json::json!({}));
    match planner.as_object_mut() {
        Some(p) => {
            p.insert("pareto_points".into(), args.points.into());
        }
        None => return Err(format!("{name}: planner: must be an object")),
    }
    let overrides = Overrides {
        planner: args.planner.map(Into::into),
        seed: args.seed,
        initial: args.initial,
    };
    let job = parse_job_with(&doc.to_string(), &overrides).map_err(|e| format!("{name}: {e}"))?;
    let result = plan(&job, PlanControl::default()).map_err(|e| e.to_string())?;
    let curve = result
        .plan
        .pareto
        .ok_or_else(|| "the planner returned no curve".to_string())?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&curve).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", render(&curve));
    }
    Ok(())
}
