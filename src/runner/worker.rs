//! Runs one queued job at a time per call of [`Worker::process_next_job`]: claim with a lease,
//! plan on a rayon pool of the job's own ([`JobPool`], through `spawn_blocking` +
//! `pool.install`, inside `catch_unwind` so a panic fails only that job), heartbeat and
//! enforce the service's time budget meanwhile, then store the outcome guarded by the lease.
//! The job's pool runs only its work, and its CPU time is the clock of the planner's own
//! budget (`planner.time_budget_s`). The result is checked and compressed for storage on the
//! same planning thread, at its lowered priority: that is tens of milliseconds of CPU per
//! plan (megabytes of trajectory), which would otherwise compete at normal priority with the
//! threads answering requests. The loops that call it live in `dispatch.rs`.

use crate::optimize::CancelReason;
use crate::planning::{JobFailure, JobPool, Progress};
use crate::render::{PlanRecord, RecordError};
use crate::runner::engine::{PlanContext, PlanEngine, PlanFailure, ValidatedJob};
use crate::runner::progress::RunningJobs;
use crate::runner::thread_priority::PlannerPriority;
use crate::store::JobId;
use crate::store::{HeartbeatOutcome, JobState, Lease, Store, StoreError, StoredResult};
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Timing of leases and jobs.
#[derive(Debug, Clone, Copy)]
pub struct WorkerConfig {
    /// A claim is owned this long without a heartbeat.
    pub lease: Duration,
    /// Wall-clock budget of one job.
    pub time_budget: Duration,
    /// Attempts that did not finish (crashes, expired leases; not drains) after which a job is
    /// failed instead of re-queued.
    pub max_attempts: u32,
}

/// How a call of [`Worker::process_next_job`] ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JobOutcome {
    /// Nothing was queued.
    Idle,
    Succeeded(JobId),
    Failed(JobId, String),
    Cancelled(JobId),
    /// Put back in the queue (shutdown).
    Requeued(JobId),
    /// The lease was lost; the outcome was discarded.
    Lost(JobId),
}

/// How long the outcome of a job is retried while the storage is unavailable: an outcome
/// computed during a short outage is stored once the storage is back; after a longer one
/// the lease has expired and the job runs again.
const OUTCOME_RETRY_FOR: Duration = Duration::from_secs(60);
/// First and longest wait between two tries of a write that found the storage unavailable.
pub const BACKOFF_MIN: Duration = Duration::from_millis(250);
pub const BACKOFF_MAX: Duration = Duration::from_secs(8);

/// The next wait of a capped exponential backoff.
pub fn next_backoff(wait: Duration) -> Duration {
    (wait * 2).min(BACKOFF_MAX)
}

/// `write` until it succeeds, fails for another reason than unavailable storage, or
/// [`OUTCOME_RETRY_FOR`] has passed, waiting with capped exponential backoff in between.
async fn while_unavailable<T, F, Fut>(store: &Store, mut write: F) -> Result<T, StoreError>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, StoreError>>,
{
    let started = Instant::now();
    let mut wait = BACKOFF_MIN;
    loop {
        match write().await {
            Err(e) if started.elapsed() < OUTCOME_RETRY_FOR => match e.unavailable() {
                Some(kind) => {
                    store.health().failed(kind);
                    tracing::warn!(error = %e, retry_in_s = wait.as_secs_f64(), "outcome not stored");
                    tokio::time::sleep(wait).await;
                    wait = next_backoff(wait);
                }
                None => return Err(e),
            },
            other => return other,
        }
    }
}

/// What the planning thread hands back: the plan record and its encoding for storage (or why
/// it could not be encoded), or why planning failed.
type Planned = Result<(Arc<PlanRecord>, Result<StoredResult, RecordError>), PlanFailure>;

/// Plan records this process made, kept after they are stored: downloads of a job just
/// planned are rendered from the record in memory instead of reading and parsing it back.
pub type PlannedRecords = moka::future::Cache<JobId, Arc<PlanRecord>>;

/// Records kept in [`PlannedRecords`] (a record is megabytes in memory).
pub const RECORDS_KEPT: u64 = 8;

/// An empty cache of recent plan records.
pub fn planned_records() -> PlannedRecords {
    moka::future::Cache::new(RECORDS_KEPT)
}

/// Claims and runs jobs.
pub struct Worker {
    pub store: Store,
    pub engine: Arc<dyn PlanEngine>,
    /// Threads of each running job's pool.
    pub job_threads: usize,
    /// How the planning threads are scheduled.
    pub priority: PlannerPriority,
    pub running: Arc<RunningJobs>,
    /// Lease owner name of this process.
    pub owner: String,
    pub config: WorkerConfig,
    /// The records of the jobs this worker planned last.
    pub planned: PlannedRecords,
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

impl Worker {
    /// Claim the oldest queued job and run it to its end; `Idle` when none is queued.
    pub async fn process_next_job(&self) -> Result<JobOutcome, StoreError> {
        let Some(claim) = self
            .store
            .claim_next(&self.owner, self.config.lease)
            .await?
        else {
            return Ok(JobOutcome::Idle);
        };
        self.store.health().recovered();
        let id = claim.id;
        let lease = Lease {
            id,
            attempt: claim.attempt,
            owner: &self.owner,
        };
        tracing::info!(job = %id, attempt = claim.attempt, "job started");
        metrics::gauge!("mmplan_jobs_running_here").increment(1.0);
        let started = Instant::now();
        let (sink, cancel) = self.running.start(id, claim.attempt);
        let ctx = PlanContext::new(sink.clone(), cancel.clone(), self.config.time_budget);
        let job = ValidatedJob {
            document: claim.document,
            seed: claim.seed,
            planner: claim.planner.clone(),
        };
        let (engine, threads, priority) = (self.engine.clone(), self.job_threads, self.priority);
        let mut task = tokio::task::spawn_blocking(move || {
            let pool = match JobPool::new(threads, "mmplan-plan", move || {
                priority.apply_to_current_thread()
            }) {
                Ok(pool) => pool,
                Err(e) => {
                    let reason = format!("no thread pool for the job: {e}");
                    return Ok(Err(PlanFailure::internal(reason)));
                }
            };
            let ctx = ctx.with_clock(pool.shared_clock());
            pool.install(|| {
                std::panic::catch_unwind(AssertUnwindSafe(|| {
                    engine.plan(&job, &ctx).map(|record| {
                        let stored = StoredResult::encode(&record);
                        (Arc::new(record), stored)
                    })
                }))
            })
        });
        // Heartbeats also persist progress for pollers served by other processes.
        let mut beat = tokio::time::interval((self.config.lease / 3).min(Duration::from_secs(1)));
        beat.tick().await;
        let budget = tokio::time::sleep(self.config.time_budget);
        tokio::pin!(budget);
        let result = loop {
            tokio::select! {
                r = &mut task => break r,
                _ = &mut budget, if !cancel.is_cancelled() => cancel.cancel(CancelReason::TimeBudget),
                _ = beat.tick() => {
                    match self.store.heartbeat(lease, self.config.lease, sink.latest().as_ref()).await {
                        Ok(HeartbeatOutcome::Owned { cancel_requested: true }) => cancel.cancel(CancelReason::User),
                        Ok(HeartbeatOutcome::Owned { .. }) => {}
                        Ok(HeartbeatOutcome::Lost) => cancel.cancel(CancelReason::LeaseLost),
                        Err(e) => tracing::warn!(job = %id, error = %e, "heartbeat failed"),
                    }
                }
            }
        };
        let elapsed_s = started.elapsed().as_secs_f64();
        // No closing heartbeat: the outcome's write is guarded by the lease and stores the
        // final progress itself, one write less per job on the single SQLite writer.
        let progress = sink.latest();
        let outcome = self
            .record(lease, result, cancel.reason(), elapsed_s, progress.as_ref())
            .await;
        self.running.finish(id);
        metrics::gauge!("mmplan_jobs_running_here").decrement(1.0);
        let label = match &outcome {
            Ok(JobOutcome::Succeeded(_)) => "succeeded",
            Ok(JobOutcome::Failed(..)) => "failed",
            Ok(JobOutcome::Cancelled(_)) => "cancelled",
            Ok(JobOutcome::Requeued(_)) => "requeued",
            Ok(JobOutcome::Lost(_)) => "lost",
            Ok(JobOutcome::Idle) | Err(_) => "error",
        };
        metrics::histogram!("mmplan_job_duration_seconds", "outcome" => label).record(elapsed_s);
        tracing::info!(job = %id, outcome = label, elapsed_s, "job ended");
        outcome
    }

    async fn record(
        &self,
        lease: Lease<'_>,
        result: Result<std::thread::Result<Planned>, tokio::task::JoinError>,
        reason: Option<CancelReason>,
        elapsed_s: f64,
        progress: Option<&Progress>,
    ) -> Result<JobOutcome, StoreError> {
        let id = lease.id;
        if reason == Some(CancelReason::LeaseLost) {
            return Ok(JobOutcome::Lost(id));
        }
        let failure = match result {
            Ok(Ok(Ok((record, Ok(stored))))) => {
                if let Some(t) = stored.truncated() {
                    tracing::warn!(job = %id, "plan cut short: {}", t.describe());
                }
                let store = &self.store;
                let stored = &stored;
                match while_unavailable(store, || {
                    store.complete(lease, stored, elapsed_s, progress)
                })
                .await
                {
                    Ok(true) => {
                        if let Some(t) = stored.truncated() {
                            let reason = serde_json::to_value(t.reason).unwrap_or_default();
                            let reason = reason.as_str().unwrap_or_default().to_string();
                            metrics::counter!("mmplan_plans_truncated_total", "reason" => reason)
                                .increment(1);
                        }
                        self.planned.insert(id, record).await;
                        return Ok(JobOutcome::Succeeded(id));
                    }
                    Ok(false) => return Ok(JobOutcome::Lost(id)),
                    Err(StoreError::NonFinite(what)) => JobFailure::internal(format!(
                        "the planner produced a non-finite number: {what}"
                    )),
                    Err(e) => return Err(e),
                }
            }
            Ok(Ok(Ok((_, Err(RecordError::NonFinite { path }))))) => JobFailure::internal(format!(
                "the planner produced a non-finite number at {path}"
            )),
            Ok(Ok(Ok((_, Err(e @ RecordError::Corrupt(_)))))) => JobFailure::internal(format!(
                "the planner produced a result that cannot be stored: {e}"
            )),
            Ok(Ok(Err(PlanFailure::Cancelled))) => match reason {
                Some(CancelReason::User) => {
                    let owned = self
                        .store
                        .finish_unsuccessful(
                            lease,
                            JobState::Cancelled,
                            "cancelled by request",
                            None,
                            progress,
                        )
                        .await?;
                    return Ok(if owned {
                        JobOutcome::Cancelled(id)
                    } else {
                        JobOutcome::Lost(id)
                    });
                }
                Some(CancelReason::Shutdown) => {
                    let owned = self.store.requeue(lease).await?;
                    return Ok(if owned {
                        JobOutcome::Requeued(id)
                    } else {
                        JobOutcome::Lost(id)
                    });
                }
                Some(CancelReason::TimeBudget) => {
                    let budget_s = self.config.time_budget.as_secs_f64();
                    JobFailure::time_budget(
                        format!("time budget of {budget_s} s exceeded"),
                        budget_s,
                    )
                }
                _ => JobFailure::internal(
                    "the planner stopped as cancelled without a cancel request",
                ),
            },
            Ok(Ok(Err(PlanFailure::Failed(failure)))) => *failure,
            Ok(Err(panic)) => JobFailure::internal(format!(
                "the planner panicked: {}",
                panic_message(panic.as_ref())
            )),
            Err(join) => {
                JobFailure::internal(format!("the planning task ended abnormally: {join}"))
            }
        };
        self.fail(lease, id, &failure, progress).await
    }

    /// End the job failed with `failure`.
    async fn fail(
        &self,
        lease: Lease<'_>,
        id: JobId,
        failure: &JobFailure,
        progress: Option<&Progress>,
    ) -> Result<JobOutcome, StoreError> {
        let store = &self.store;
        let text = failure.summary();
        let owned = while_unavailable(store, || {
            store.finish_unsuccessful(lease, JobState::Failed, &text, Some(failure), progress)
        })
        .await?;
        Ok(if owned {
            JobOutcome::Failed(id, text)
        } else {
            JobOutcome::Lost(id)
        })
    }
}
