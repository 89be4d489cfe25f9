//! The service benchmark: `cargo bench --bench service -- [OPTIONS]` (`-- --help` lists
//! them). It plans a set of optimizer jobs (thesis cases and generated layouts) with the CLI
//! alone, on one thread and on every core, then starts the release `mmplan serve` once per
//! planner priority and concurrency and posts 1, 2, 4 and 8 of the jobs at once, with and
//! without two CPU-bound programs of its own beside it. Per case it prints the throughput
//! against the ideal of every core busy with single-threaded solo runs, each job's planning
//! time against its solo time, whether every plan is its solo plan bit for bit, and the POST
//! latency (p99) of the job submissions and of idempotent replays posted throughout.
//!
//! `-- --micro` runs the criterion micro benchmarks of the work behind the hot requests
//! instead ([`micro`]). Test code, not part of the product.

#[path = "../../tests/support/layouts.rs"]
#[allow(dead_code)]
mod layouts;
mod micro;
mod run;
mod server;
mod workload;

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

/// Options of the benchmark.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "service",
    about = "Concurrent optimizer jobs on the release service"
)]
pub struct Args {
    /// Jobs posted at once, one case each.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8")]
    pub jobs: Vec<usize>,
    /// `--concurrent-jobs` of the service: `posted` (as many as the jobs posted at once),
    /// `default` (the service's default, one per worker thread) or a number.
    #[arg(long = "planned-at-once", default_value = "posted")]
    pub planned_at_once: String,
    /// CPU-bound programs running beside the service, one case each.
    #[arg(long, value_delimiter = ',', default_value = "0,2")]
    pub neighbours: Vec<usize>,
    /// `--planner-priority` values of the service, one set of cases each.
    #[arg(long, value_delimiter = ',', default_value = "default")]
    pub priority: Vec<String>,
    /// `--worker-threads` of the service (threads of each job's pool; 0: one per core).
    #[arg(long, default_value_t = 0)]
    pub worker_threads: usize,
    /// Longest wait for the jobs of one case [s]; the jobs not finished by then are reported.
    #[arg(long = "case-limit-seconds", default_value_t = 300.0)]
    pub case_limit_s: f64,
    /// Idempotent replays of a submission posted per second during each case.
    #[arg(long = "replay-rate", default_value_t = 10.0)]
    pub replay_rate: f64,
    /// Generated layouts in the job set (the first seeds the CLI plans feasibly).
    #[arg(long, default_value_t = 2)]
    pub layouts: usize,
    /// The `mmplan` binary (default: the one cargo built for this benchmark).
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// The criterion micro benchmarks instead.
    #[arg(long)]
    pub micro: bool,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    pub bench: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    if args.micro {
        micro::run();
        return ExitCode::SUCCESS;
    }
    match run::benchmark(&args) {
        Ok(table) => {
            print!("{table}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("service benchmark: {e}");
            ExitCode::FAILURE
        }
    }
}
