//! Options of `mmplan serve` (flags or environment variables) and the configuration of the
//! service's parts derived from them.

use crate::auth::{AuthMode, AuthSettings};
use crate::http::HttpConfig;
use crate::runner::engine::ServiceLimits;
use crate::runner::thread_priority::PlannerPriority;
use clap::{Args, ValueEnum};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// Log line format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LogFormat {
    Text,
    Json,
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 && v < 1e9 {
        Ok(v)
    } else {
        Err(format!("`{s}` must be a positive number of seconds"))
    }
}

fn max_tasks(s: &str) -> Result<usize, String> {
    let limit = crate::job::MAX_TASKS;
    match s.parse::<usize>() {
        Ok(n) if (1..=limit).contains(&n) => Ok(n),
        _ => Err(format!("`{s}` must be a number of tasks from 1 to {limit}")),
    }
}

fn database_url(s: &str) -> Result<String, String> {
    let known = ["sqlite:", "postgres://", "postgresql://"];
    if known.iter().any(|p| s.starts_with(p)) {
        Ok(s.to_string())
    } else {
        Err("must start with sqlite: (embedded file), postgres:// or postgresql://".to_string())
    }
}

/// Options of `mmplan serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address to listen on (port 0 picks a free port).
    #[arg(long, env = "MMPLAN_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Database: `sqlite://PATH` (embedded, created if missing, one process per file) or
    /// `postgres://USER:PASSWORD@HOST/DB` (shared by several replicas; the database must exist).
    #[arg(long, env = "DATABASE_URL", default_value = "sqlite://mmplan.db", value_parser = database_url)]
    pub database_url: String,
    /// Threads of the rayon pool that runs planning jobs (0: one per core).
    #[arg(long, env = "MMPLAN_WORKER_THREADS", default_value_t = 0)]
    pub worker_threads: usize,
    /// CPU priority of the planning threads: a nice value 0–19 (normal scheduling; the
    /// default 1 keeps planning a fair share of a host shared with other busy programs while
    /// request handling, at 0, wins every tie for a core) or `idle` (Linux SCHED_IDLE:
    /// planning uses only the cores everything else leaves free; on a busy host it starves).
    #[arg(long, env = "MMPLAN_PLANNER_PRIORITY", default_value = "1")]
    pub planner_priority: PlannerPriority,
    /// Jobs planned at the same time (default: the number of worker threads).
    #[arg(long, env = "MMPLAN_CONCURRENT_JOBS")]
    pub concurrent_jobs: Option<usize>,
    /// Queued jobs accepted before POST /v1/jobs answers 503.
    #[arg(long, env = "MMPLAN_QUEUE_CAPACITY", default_value_t = 1000)]
    pub queue_capacity: u64,
    /// Memory for rendered downloads (trajectories, plans, histories, plots), in MiB; results
    /// are immutable, so each representation is rendered and compressed once (0: no cache).
    #[arg(
        long = "download-cache-mb",
        env = "MMPLAN_DOWNLOAD_CACHE_MB",
        default_value_t = 256
    )]
    pub download_cache_mb: u64,
    /// Largest accepted request body in bytes (larger: 413).
    #[arg(long, env = "MMPLAN_MAX_BODY_BYTES", default_value_t = 1 << 20)]
    pub max_body_bytes: usize,
    /// Seconds a request may take until its answer starts (larger: 503 request-timeout). The
    /// event stream of a job is not limited, and the body of a large download may take longer
    /// to send.
    #[arg(long = "request-timeout-seconds", env = "MMPLAN_REQUEST_TIMEOUT_SECONDS", default_value = "30", value_parser = positive_seconds)]
    pub request_timeout_s: f64,
    /// Wall-clock budget of one job in seconds; a job over it fails.
    #[arg(long = "job-time-budget-seconds", env = "MMPLAN_JOB_TIME_BUDGET", default_value = "300", value_parser = positive_seconds)]
    pub job_time_budget_s: f64,
    /// Most tasks in one job (at most the document limit, which is also the default).
    #[arg(long, env = "MMPLAN_MAX_TASKS", default_value_t = crate::job::MAX_TASKS, value_parser = max_tasks)]
    pub max_tasks: usize,
    /// Seconds a worker owns a claimed job without a heartbeat.
    #[arg(long = "lease-seconds", env = "MMPLAN_LEASE_SECONDS", default_value = "30", value_parser = positive_seconds)]
    pub lease_s: f64,
    /// Attempts after which a job that never finished (crashes, expired leases) is failed;
    /// a run re-queued by a drain (SIGTERM) does not count.
    #[arg(long, env = "MMPLAN_MAX_ATTEMPTS", default_value_t = 3)]
    pub max_attempts: u32,
    /// Seconds running jobs get to finish on SIGTERM before they are re-queued.
    #[arg(long = "drain-seconds", env = "MMPLAN_DRAIN_SECONDS", default_value = "15", value_parser = positive_seconds)]
    pub drain_s: f64,
    /// Connections of the database reader pool (SQLite), or of the pool minus two (PostgreSQL).
    #[arg(long, env = "MMPLAN_DB_READERS", default_value_t = 4)]
    pub db_readers: u32,
    /// Log format.
    #[arg(long, env = "MMPLAN_LOG_FORMAT", value_enum, default_value = "text")]
    pub log_format: LogFormat,
    /// Access control: auto (on for a non-loopback address or when tokens are configured),
    /// required, or off.
    #[arg(long, env = "MMPLAN_AUTH", value_enum, default_value = "auto")]
    pub auth: AuthMode,
    /// Tokens file (JSON, or TOML when named *.toml): a list of {name, sha256, role}.
    #[arg(long, env = "MMPLAN_TOKENS_FILE")]
    pub tokens_file: Option<PathBuf>,
    /// Inline tokens `name:role:sha256hex,…` (digests from `mmplan token hash`).
    #[arg(long, env = "MMPLAN_TOKENS", hide_env_values = true)]
    pub tokens: Option<String>,
    /// Requests per minute per token (per client IP without one); 0 turns the limit off.
    #[arg(long, env = "MMPLAN_RATE_LIMIT_PER_MINUTE", default_value_t = 600)]
    pub rate_limit_per_minute: u32,
    /// Requests a caller may send at once before the per-minute rate applies.
    #[arg(long, env = "MMPLAN_RATE_LIMIT_BURST", default_value_t = 100)]
    pub rate_limit_burst: u32,
}

impl ServeArgs {
    /// The defaults, with another listen address and database (for tests and embedding).
    pub fn with(listen: SocketAddr, database_url: impl Into<String>) -> Self {
        #[derive(clap::Parser)]
        struct Wrapper {
            #[command(flatten)]
            args: ServeArgs,
        }
        let mut args = <Wrapper as clap::Parser>::parse_from(["serve"]).args;
        args.listen = listen;
        args.database_url = database_url.into();
        args
    }

    pub fn job_limits(&self) -> ServiceLimits {
        ServiceLimits {
            max_tasks: self.max_tasks,
            time_budget: Duration::from_secs_f64(self.job_time_budget_s),
        }
    }

    /// Access control as configured by these options.
    pub fn auth_settings(&self) -> AuthSettings {
        AuthSettings {
            mode: self.auth,
            listen: self.listen,
            tokens_file: self.tokens_file.clone(),
            tokens: self.tokens.clone(),
            rate_limit_per_minute: self.rate_limit_per_minute,
            rate_limit_burst: self.rate_limit_burst,
        }
    }

    /// What the HTTP layer needs of these options.
    pub fn http_config(&self) -> HttpConfig {
        HttpConfig {
            max_body_bytes: self.max_body_bytes,
            queue_capacity: self.queue_capacity,
            download_cache_bytes: self.download_cache_mb.saturating_mul(1 << 20),
            request_timeout: Duration::from_secs_f64(self.request_timeout_s),
        }
    }

    /// Rayon threads, resolving 0 to the number of cores.
    pub fn resolved_worker_threads(&self) -> usize {
        match self.worker_threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_serve_options_need_no_token_and_limit_each_caller() {
        let args = ServeArgs::with("127.0.0.1:8080".parse().unwrap(), "sqlite://unused.db");
        let auth = crate::auth::AuthConfig::from_settings(&args.auth_settings()).unwrap();
        assert!(!auth.required);
        assert_eq!(
            auth.rate_limit,
            crate::auth::RateLimit {
                per_minute: 600,
                burst: 100
            }
        );
    }

    #[test]
    fn requests_time_out_after_30_s_unless_configured() {
        let mut args = ServeArgs::with("127.0.0.1:8080".parse().unwrap(), "sqlite://unused.db");
        assert_eq!(args.http_config().request_timeout, Duration::from_secs(30));
        args.request_timeout_s = 0.25;
        assert_eq!(
            args.http_config().request_timeout,
            Duration::from_millis(250)
        );
        assert!(positive_seconds("0").is_err());
    }

    #[test]
    fn database_urls_of_both_backends_are_accepted_and_others_name_the_rule() {
        for ok in [
            "sqlite://mmplan.db",
            "sqlite:data/x.db",
            "postgres://u:p@db:5432/mmplan",
            "postgresql://db/mmplan?sslmode=require",
        ] {
            assert_eq!(database_url(ok).as_deref(), Ok(ok));
        }
        for bad in ["mysql://x", "", "mmplan.db"] {
            let err = database_url(bad).unwrap_err();
            assert!(err.contains("postgres://"), "{err}");
        }
    }
}
