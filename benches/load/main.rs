//! The load benchmark of the service: `cargo bench --bench load -- [OPTIONS]` (`-- --help`
//! lists them). It starts the real `mmplan serve` on a free loopback port with a fresh SQLite
//! file, runs three open-loop scenarios against it ([`scenarios`]), stops it, and prints one
//! table with p50/p90/p99/max per scenario and pass/fail against the latency targets of
//! docs/performance.md. A missed target is reported, not an error: the benchmark fails only
//! when it cannot run. All traffic goes to 127.0.0.1; request counts are `rate × duration`.
//!
//! The service is the `mmplan` binary cargo builds for the benchmark with the bench profile
//! (release settings): `target/release/mmplan`; `--binary` names another one. Test code, not
//! part of the product; `tests/loadtest.rs` includes this file to run it with tiny settings.

// The modules' unit tests run in tests/loadtest.rs, which includes this file. `cargo check
// --all-targets` also compiles the benchmark with cfg(test) but without the test harness,
// which drops the test functions and leaves their helpers and imports unused.
#![cfg_attr(test, allow(dead_code, unused_imports))]

mod api;
mod fsync_probe;
mod open_loop;
mod report;
mod scenarios;
mod server;
mod server_side;

use clap::Parser;
use mmplan::runner::thread_priority::set_current_thread_nice;
use open_loop::Timetable;
use report::Report;
use scenarios::{LoadSettings, ingest_only, run_scenarios};
use server::{ServerOptions, ServerProcess};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Why the benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error("{0}")]
    Settings(String),
    #[error("I/O: {0}")]
    Io(#[source] std::io::Error),
    #[error("cannot start the service `{binary}`: {source}")]
    Spawn {
        binary: String,
        #[source]
        source: std::io::Error,
    },
    #[error("the service exited before it was ready ({status}); its last log lines:\n{log}")]
    ServerExited { status: String, log: String },
    #[error("{url} did not answer 200 within {waited_s} s; the service's last log lines:\n{log}")]
    NotReady {
        url: String,
        waited_s: f64,
        log: String,
    },
    #[error("HTTP client: {0}")]
    Http(#[source] reqwest::Error),
    #[error("{what}: unexpected status {status}: {body}")]
    Unexpected {
        what: String,
        status: u16,
        body: String,
    },
    #[error("{what} did not happen within {waited_s} s")]
    Timeout { what: String, waited_s: f64 },
    #[error("job {id} ended {state}: {reason}")]
    JobFailed {
        id: String,
        state: String,
        reason: String,
    },
    #[error("internal error: {0}")]
    Internal(String),
}

fn bounded(
    name: &'static str,
    max: f64,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            Err(format!(
                "{name} must be positive and at most {max} (is {s})"
            ))
        }
    }
}

/// Options of the load benchmark.
#[derive(Debug, Clone, clap::Args)]
pub struct LoadtestArgs {
    /// Requests per second of scenario 1 (POST /v1/jobs, thesis case 4, benchmark planner).
    #[arg(long, default_value = "200", value_parser = bounded("--post-rate", 5000.0))]
    pub post_rate: f64,
    /// Requests per second of scenario 2 (GET the trajectory, JSON and gzip in turn).
    #[arg(long, default_value = "50", value_parser = bounded("--download-rate", 5000.0))]
    pub download_rate: f64,
    /// Requests per second of scenario 3 (GET /livez while optimizer jobs run).
    #[arg(long, default_value = "20", value_parser = bounded("--livez-rate", 5000.0))]
    pub livez_rate: f64,
    /// Seconds each timed scenario lasts.
    #[arg(long = "duration-seconds", default_value = "10", value_parser = bounded("--duration-seconds", 600.0))]
    pub duration_s: f64,
    /// Optimizer jobs (thesis case 6) keeping the planning pool busy in scenario 3.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub optimizer_jobs: u32,
    /// `--worker-threads` of the service (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub worker_threads: usize,
    /// Seconds after which a request counts as failed.
    #[arg(long = "request-timeout-seconds", default_value = "5", value_parser = bounded("--request-timeout-seconds", 60.0))]
    pub request_timeout_s: f64,
    /// Nice value of the load generator's threads (-20 to 0). On two cores the generator
    /// shares the CPUs with the service; a higher priority keeps its own lateness (the
    /// "generator lag" column) out of the service's numbers, as a client on another host
    /// would. Below 0 needs root or CAP_SYS_NICE; if refused, the generator runs at 0 and
    /// the report says so. The service always runs at normal priority.
    #[arg(long, default_value_t = -10, value_parser = clap::value_parser!(i8).range(-20..=0), allow_negative_numbers = true)]
    pub generator_nice: i8,
    /// The binary to run as `<binary> serve` (default: the `mmplan` cargo built for this
    /// benchmark, target/release/mmplan under `cargo bench`).
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

impl LoadtestArgs {
    /// The settings of [`run_scenarios`] for a service with `worker_threads` (0: per core).
    pub fn settings(&self) -> LoadSettings {
        let threads = match self.worker_threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        };
        LoadSettings {
            post_rate_per_s: self.post_rate,
            download_rate_per_s: self.download_rate,
            livez_rate_per_s: self.livez_rate,
            duration: Duration::from_secs_f64(self.duration_s),
            optimizer_jobs: self.optimizer_jobs as usize,
            running_target: threads,
            request_timeout: Duration::from_secs_f64(self.request_timeout_s),
        }
    }
}

/// Start the service, run the scenarios, stop the service (also on error), and return the
/// report; the service's exit is added to the notes.
pub fn run_benchmark(args: &LoadtestArgs) -> Result<Report, LoadError> {
    let settings = args.settings();
    let binary = args
        .binary
        .clone()
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_mmplan")));
    let posts = Timetable {
        rate_per_s: settings.post_rate_per_s,
        duration: settings.duration,
    }
    .count();
    let options = ServerOptions {
        binary,
        worker_threads: args.worker_threads,
        queue_capacity: posts as u64 + 100,
        concurrent_jobs: None,
    };
    // Before any load: the disk's sync latency, the floor under a durable POST.
    let fsync = fsync_probe::probe(&std::env::temp_dir(), 200).map_err(LoadError::Io)?;
    // Threads inherit the nice value of the thread that creates them: set it on this thread
    // before the runtime (and the timetable thread it starts) exists. The service resets it.
    let generator = set_current_thread_nice(i32::from(args.generator_nice));
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(LoadError::Io)?;
    // First scenario 1 alone on a service that plans nothing: the cost of accepting jobs
    // without the planning threads competing for the cores. It goes first, on a quiet machine;
    // what it leaves (2000 queued jobs) is deleted with its temporary directory.
    let ingest_options = ServerOptions {
        concurrent_jobs: Some(0),
        ..options.clone()
    };
    // The server guards live outside the runtime, so stopping one never blocks async code.
    let mut ingest_server = runtime.block_on(ServerProcess::start(&ingest_options))?;
    let ingest = runtime.block_on(ingest_only(ingest_server.base_url(), &settings));
    let ingest_stopped = ingest_server.stop();
    let (row, note) = ingest?;
    let mut server = runtime.block_on(ServerProcess::start(&options))?;
    let outcome = runtime.block_on(run_scenarios(server.base_url(), &settings));
    let stopped = server.stop();
    let mut report = outcome?;
    report.scenarios.insert(1, row);
    report.notes.insert(2, note);
    report.notes.push(format!(
        "disk: sync of a 4 kB append in {} (where the database is) p50 {:.2} ms, p99 {:.2} ms, \
         max {:.2} ms over {} samples: the floor under each POST (one WAL sync per commit)",
        std::env::temp_dir().display(),
        fsync.p50_ms,
        fsync.p99_ms,
        fsync.max_ms,
        fsync.samples
    ));
    report.notes.push(match generator {
        Ok(()) => format!("load generator threads at nice {}", args.generator_nice),
        Err(e) => format!(
            "load generator threads at nice 0: nice {} was refused ({e}; needs root or CAP_SYS_NICE)",
            args.generator_nice
        ),
    });
    report.notes.push(format!(
        "service: `mmplan serve --queue-capacity {} --worker-threads {}`, {stopped}; \
         for the ingest-only row the same with `--concurrent-jobs 0`, {ingest_stopped}",
        options.queue_capacity, options.worker_threads
    ));
    Ok(report)
}

/// Run the benchmark and print the table (or JSON).
pub fn run(args: &LoadtestArgs) -> Result<(), String> {
    let report = run_benchmark(args).map_err(|e| e.to_string())?;
    if args.json {
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        println!("{text}");
    } else {
        print!("{}", report.render());
    }
    Ok(())
}

/// The command line of `cargo bench --bench load -- [OPTIONS]`.
#[derive(Parser)]
#[command(
    name = "load",
    about = "Load benchmark of the service: starts `mmplan serve` itself, prints p50/p99 vs targets"
)]
pub struct Cli {
    #[command(flatten)]
    pub args: LoadtestArgs,
    /// Passed by `cargo bench`; ignored.
    #[arg(long, hide = true)]
    pub bench: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli.args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("load benchmark: {e}");
            ExitCode::from(2)
        }
    }
}
