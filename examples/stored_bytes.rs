//! Bytes the service stores per finished job, for the six thesis cases planned by the
//! optimizer with their own seeds: the plan record (the one thing stored now) against the
//! four-table format of earlier versions (plan resource, gzip trajectory table, history,
//! gzip plots and plan model), rendered from the same result.
//!
//! `cargo run --release --example stored_bytes`

use mmplan::job::{Job, JobLimits};
use mmplan::planning::PlanControl;
use mmplan::render::plots::{PLOTS, plot};
use mmplan::render::{PlanRecord, TrajectoryTable, gzip, history_json, plan_json};

/// Bytes of one result in the earlier format: `results.plan`, `trajectories.table_gzip`,
/// `histories.history` and `artifacts.body_gzip` of every plot and of `plan-model.json`.
fn earlier_format_bytes(record: &PlanRecord) -> usize {
    let plan = &record.result.plan;
    let table = TrajectoryTable::from_samples(&plan.samples);
    let table_gzip = gzip(&serde_json::to_vec(&table).expect("a table serialises"));
    let plots: usize = PLOTS
        .iter()
        .filter_map(|name| plot(record, name))
        .map(|svg| gzip(svg.expect("the plot draws").as_bytes()).len())
        .sum();
    let model = gzip(&serde_json::to_vec(&plan.without_samples()).expect("a plan serialises"));
    plan_json(record).len() + table_gzip.len() + history_json(record).len() + plots + model.len()
}

fn main() -> anyhow::Result<()> {
    let root = env!("CARGO_MANIFEST_DIR");
    println!("case  samples  earlier format [B]  plan record [B]  record JSON [B]");
    for case in 1..=6 {
        let text = std::fs::read_to_string(format!("{root}/examples/thesis-case{case}.json"))?;
        let job = Job::from_json_str(&text, &JobLimits::default())?;
        let result = mmplan::planning::plan(&job, PlanControl::default())?;
        let record = PlanRecord { job, result };
        let encoded = record.encode()?;
        println!(
            "{case:>4}  {:>7}  {:>18}  {:>15}  {:>15}",
            record.result.plan.samples.len(),
            earlier_format_bytes(&record),
            encoded.gzip.len(),
            encoded.json_bytes
        );
    }
    Ok(())
}
