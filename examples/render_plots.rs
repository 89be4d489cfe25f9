//! Render the SVG plots of thesis cases 1 and 3 into `docs/img/`.
//!
//! `cargo run --example render_plots [-- MAX_ITERATIONS]` — case 1 with the benchmark
//! planner, case 3 with both planners (the optimizer capped at MAX_ITERATIONS, default 20,
//! seed 7, fixed initial solution).

use mmplan::cli::plan::{InitialChoice, Overrides, parse_job_with};
use mmplan::job::{Job, PlannerKind};
use mmplan::planning::{PlanControl, plan_benchmark, plan_optimized};
use mmplan::plots::{convergence, energy_over_time, motion, top_view};
use std::path::Path;

fn load(case: u32, planner: PlannerKind, max_iterations: u32) -> anyhow::Result<Job> {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/examples/thesis-case{case}.json"))?;
    let mut doc: serde_json::Value = serde_json::from_str(&text)?;
    doc["planner"]["max_iterations"] = max_iterations.into();
    let overrides = Overrides {
        planner: Some(planner),
        seed: Some(7),
        initial: Some(InitialChoice::Fixed),
    };
    parse_job_with(&doc.to_string(), &overrides).map_err(anyhow::Error::msg)
}

fn write(dir: &Path, name: &str, svg: &str) -> anyhow::Result<()> {
    let path = dir.join(name);
    std::fs::write(&path, svg)?;
    println!("wrote {}", path.display());
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let max_iterations: u32 = match std::env::args().nth(1) {
        Some(arg) => arg.parse()?,
        None => 20,
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/img");
    std::fs::create_dir_all(&dir)?;

    let case1 = load(1, PlannerKind::Benchmark, max_iterations)?;
    let plan1 = plan_benchmark(&case1)?;
    write(
        &dir,
        "case1-benchmark-top-view.svg",
        &top_view(&case1, &plan1)?,
    )?;
    write(
        &dir,
        "case1-benchmark-energy.svg",
        &energy_over_time(&[("benchmark", &plan1)])?,
    )?;

    let case3 = load(3, PlannerKind::Optimized, max_iterations)?;
    let benchmark3 = plan_benchmark(&case3)?;
    let optimized3 = plan_optimized(&case3, PlanControl::default())?;
    let plan3 = &optimized3.plan;
    write(
        &dir,
        "case3-optimized-top-view.svg",
        &top_view(&case3, plan3)?,
    )?;
    write(
        &dir,
        "case3-benchmark-top-view.svg",
        &top_view(&case3, &benchmark3)?,
    )?;
    write(
        &dir,
        "case3-energy.svg",
        &energy_over_time(&[("benchmark", &benchmark3), ("optimized", plan3)])?,
    )?;
    write(
        &dir,
        "case3-convergence.svg",
        &convergence(&optimized3.history)?,
    )?;
    write(
        &dir,
        "case3-motion.svg",
        &motion(plan3, &case3.robot().limits)?,
    )?;
    Ok(())
}
