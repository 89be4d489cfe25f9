//! `mmplan serve` and its `Application`: the store, the workers (each running job on a
//! rayon pool of its own) and the HTTP server, built from [`ServeArgs`] and a
//! [`PlanEngine`]. `build` binds the listener (port 0 picks a free one);
//! `run_until_stopped` serves until SIGTERM, Ctrl-C or [`ShutdownHandle::shutdown`], then
//! drains: readiness fails and new jobs get 503, event streams close, running jobs get the
//! drain period to finish and are then re-queued, and the server exits (within 25 s with the
//! default 15 s drain).

use crate::auth::AuthConfig;
use crate::config::ServeArgs;
use crate::http::{self, AppState};
use crate::runner::dispatch::Dispatcher;
use crate::runner::engine::PlanEngine;
use crate::runner::progress::RunningJobs;
use crate::runner::worker::{Worker, WorkerConfig};
use crate::store::Store;
use anyhow::Context;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::{Notify, watch};

/// Time running jobs get after the drain period to stop and re-queue themselves.
const REQUEUE_WAIT: Duration = Duration::from_secs(3);
/// Time open connections get to finish once the server stops.
const HTTP_CLOSE_WAIT: Duration = Duration::from_secs(3);

/// A built, not yet running service.
pub struct Application {
    listener: TcpListener,
    state: AppState,
    stop: watch::Sender<bool>,
    concurrency: usize,
    /// Time running jobs get to finish on shutdown before they are re-queued.
    drain: Duration,
}

/// Asks a running [`Application`] to shut down gracefully (as SIGTERM does).
#[derive(Clone)]
pub struct ShutdownHandle(watch::Sender<bool>);

impl ShutdownHandle {
    pub fn shutdown(&self) {
        self.0.send_replace(true);
    }
}

impl Application {
    /// Open the database (re-queueing jobs a crash left running), set up the workers and
    /// bind the listener.
    pub async fn build(config: ServeArgs, engine: Arc<dyn PlanEngine>) -> anyhow::Result<Self> {
        // Before anything is opened: refuse a non-loopback address without tokens.
        let auth = AuthConfig::from_settings(&config.auth_settings())?;
        if auth.required {
            tracing::info!(
                tokens = auth.tokens.entries().len(),
                "access control on: API requests need a bearer token"
            );
        }
        let store = Store::open(&config.database_url, config.db_readers)
            .await
            .with_context(|| format!("opening {}", config.database_url))?;
        // One process per SQLite file: whatever it left running is dead. On a shared
        // PostgreSQL database only expired leases are (other replicas' jobs are alive).
        let (requeued, failed) = store
            .recover_running(store.is_shared(), config.max_attempts)
            .await?;
        if requeued + failed > 0 {
            tracing::warn!(
                requeued,
                failed,
                "recovered jobs left running by a previous run"
            );
        }
        let threads = config.resolved_worker_threads();
        let worker = Arc::new(Worker {
            store: store.clone(),
            engine: engine.clone(),
            job_threads: threads,
            priority: config.planner_priority,
            running: Arc::new(RunningJobs::new()),
            owner: format!("{}-{}", std::process::id(), uuid::Uuid::new_v4()),
            config: WorkerConfig {
                lease: Duration::from_secs_f64(config.lease_s),
                time_budget: Duration::from_secs_f64(config.job_time_budget_s),
                max_attempts: config.max_attempts,
            },
            planned: crate::runner::worker::planned_records(),
        });
        let listener = TcpListener::bind(config.listen)
            .await
            .with_context(|| format!("binding {}", config.listen))?;
        let concurrency = config.concurrent_jobs.unwrap_or(threads);
        let drain = Duration::from_secs_f64(config.drain_s);
        let metrics = http::metrics::handle();
        // Exported from the start, so that a dashboard sees 0 rather than no series.
        metrics::counter!("mmplan_plans_truncated_total", "reason" => "time_budget").increment(0);
        let state = AppState::new(
            store,
            engine,
            worker,
            Arc::new(Notify::new()),
            config.http_config(),
            metrics,
            auth,
        );
        Ok(Self {
            listener,
            state,
            stop: watch::channel(false).0,
            concurrency,
            drain,
        })
    }

    pub fn address(&self) -> SocketAddr {
        self.listener
            .local_addr()
            .expect("a bound listener has an address")
    }

    pub fn port(&self) -> u16 {
        self.address().port()
    }

    /// The worker, so tests can run `process_next_job` themselves (with 0 concurrent jobs).
    pub fn worker(&self) -> Arc<Worker> {
        self.state.worker.clone()
    }

    pub fn state(&self) -> AppState {
        self.state.clone()
    }

    pub fn shutdown_handle(&self) -> ShutdownHandle {
        ShutdownHandle(self.stop.clone())
    }

    /// Serve until asked to stop, then shut down gracefully.
    pub async fn run_until_stopped(self) -> anyhow::Result<()> {
        let state = self.state.clone();
        let dispatcher =
            Dispatcher::start(state.worker.clone(), state.wake.clone(), self.concurrency);
        let (http_stop, http_stopped) = tokio::sync::oneshot::channel::<()>();
        let router = http::router(state.clone());
        let mut server = tokio::spawn(async move {
            let service = router.into_make_service_with_connect_info::<SocketAddr>();
            axum::serve(self.listener, service)
                .with_graceful_shutdown(async move {
                    let _ = http_stopped.await;
                })
                .await
        });
        let mut stop = self.stop.subscribe();
        let early_end = tokio::select! {
            _ = wait_for_signal(&mut stop) => None,
            r = &mut server => Some(r),
        };
        tracing::info!("shutting down: draining jobs");
        state.begin_draining();
        dispatcher.shutdown(self.drain, REQUEUE_WAIT).await;
        let _ = http_stop.send(());
        let served = match early_end {
            Some(r) => r,
            None => match tokio::time::timeout(HTTP_CLOSE_WAIT, &mut server).await {
                Ok(r) => r,
                Err(_) => {
                    server.abort();
                    Ok(Ok(()))
                }
            },
        };
        state.store.close().await;
        tracing::info!("stopped");
        served
            .context("the HTTP server task failed")?
            .context("serving HTTP")
    }
}

fn init_logging(format: crate::config::LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    let _ = match format {
        crate::config::LogFormat::Text => builder.try_init(),
        crate::config::LogFormat::Json => builder.json().try_init(),
    };
}

/// `mmplan serve`: run the service with the planner until SIGTERM or Ctrl-C.
pub fn serve_command(args: ServeArgs) -> anyhow::Result<()> {
    let engine = Arc::new(crate::runner::planner_engine::PlannerEngine::new(
        args.job_limits(),
    ));
    serve_with_engine(args, engine)
}

/// Run the service with `engine` on a new Tokio runtime until SIGTERM or Ctrl-C, logging to
/// stderr in `args.log_format`.
pub fn serve_with_engine(args: ServeArgs, engine: Arc<dyn PlanEngine>) -> anyhow::Result<()> {
    init_logging(args.log_format);
    // The threads that answer requests, and those the store creates from this one,
    // preempt planning at once when they wake (best effort).
    let _ = crate::runner::thread_priority::set_current_thread_slice(
        crate::runner::thread_priority::REQUEST_THREAD_SLICE,
    );
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .on_thread_start(|| {
            // Request handling preempts planning at once when it wakes (best effort).
            let _ = crate::runner::thread_priority::set_current_thread_slice(
                crate::runner::thread_priority::REQUEST_THREAD_SLICE,
            );
        })
        .build()?;
    runtime.block_on(async move {
        let app = Application::build(args, engine).await?;
        tracing::info!(address = %app.address(), "mmplan service listening");
        app.run_until_stopped().await
    })
}

async fn wait_for_signal(stop: &mut watch::Receiver<bool>) {
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = terminate => {}
        _ = tokio::signal::ctrl_c() => {}
        _ = stop.wait_for(|s| *s) => {}
    }
}
