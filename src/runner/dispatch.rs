//! The loops that keep workers busy: `concurrency` dispatchers each call
//! [`Worker::process_next_job`] until stopped, woken by new submissions (or a poll interval),
//! plus a reaper that re-queues jobs whose lease expired. Shutdown stops claiming, lets
//! running jobs finish for a drain period, then cancels them for re-queueing.

use crate::optimize::CancelReason;
use crate::runner::worker::{BACKOFF_MIN, JobOutcome, Worker, next_backoff};
use crate::store::Lease;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{Notify, watch};
use tokio::task::JoinSet;

/// Poll interval of idle dispatchers (submissions in this process wake them at once).
const IDLE_POLL: Duration = Duration::from_millis(500);

/// Running dispatcher loops.
pub struct Dispatcher {
    worker: Arc<Worker>,
    wake: Arc<Notify>,
    stop: watch::Sender<bool>,
    tasks: JoinSet<()>,
}

impl Dispatcher {
    /// Start `concurrency` dispatcher loops and the lease reaper.
    pub fn start(worker: Arc<Worker>, wake: Arc<Notify>, concurrency: usize) -> Self {
        let (stop, _) = watch::channel(false);
        let mut tasks = JoinSet::new();
        for _ in 0..concurrency {
            let (worker, wake, mut stop) = (worker.clone(), wake.clone(), stop.subscribe());
            tasks.spawn(async move {
                // A claim or write that cannot commit is retried after a wait that doubles
                // up to BACKOFF_MAX, not at once.
                let mut backoff = BACKOFF_MIN;
                while !*stop.borrow() {
                    match worker.process_next_job().await {
                        Ok(JobOutcome::Idle) => {
                            backoff = BACKOFF_MIN;
                            tokio::select! {
                                _ = wake.notified() => {}
                                _ = tokio::time::sleep(IDLE_POLL) => {}
                                _ = stop.changed() => {}
                            }
                        }
                        Ok(_) => backoff = BACKOFF_MIN,
                        Err(e) => {
                            if let Some(kind) = e.unavailable() {
                                worker.store.health().failed(kind);
                            }
                            tracing::error!(error = %e, retry_in_s = backoff.as_secs_f64(),
                                "worker could not process a job");
                            tokio::select! {
                                _ = tokio::time::sleep(backoff) => {}
                                _ = stop.changed() => {}
                            }
                            backoff = next_backoff(backoff);
                        }
                    }
                }
            });
        }
        if concurrency > 0 {
            let (worker, mut stop) = (worker.clone(), stop.subscribe());
            tasks.spawn(async move {
                let max = worker.config.max_attempts;
                while !*stop.borrow() {
                    tokio::select! {
                        _ = tokio::time::sleep(worker.config.lease) => {}
                        _ = stop.changed() => break,
                    }
                    match worker.store.recover_running(true, max).await {
                        Ok((0, 0)) => {}
                        Ok((requeued, failed)) => {
                            tracing::warn!(requeued, failed, "recovered jobs with expired leases")
                        }
                        Err(e) => {
                            if let Some(kind) = e.unavailable() {
                                worker.store.health().failed(kind);
                            }
                            tracing::error!(error = %e, "lease reaper failed")
                        }
                    }
                }
            });
        }
        Self {
            worker,
            wake,
            stop,
            tasks,
        }
    }

    /// Wake an idle dispatcher (a job was queued).
    pub fn wake(&self) {
        self.wake.notify_one();
    }

    /// Stop claiming; give running jobs `drain` to finish, then cancel them (they re-queue
    /// themselves) and wait at most `requeue` more; jobs still running after that are put
    /// back in the queue directly, guarded by their lease, and their late results discarded.
    pub async fn shutdown(mut self, drain: Duration, requeue: Duration) {
        let _ = self.stop.send(true);
        let wait_all = async { while self.tasks.join_next().await.is_some() {} };
        if tokio::time::timeout(drain, wait_all).await.is_ok() {
            return;
        }
        let running = self.worker.running.cancel_all(CancelReason::Shutdown);
        tracing::warn!(
            jobs = running.len(),
            "drain period over: re-queueing running jobs"
        );
        let wait_all = async { while self.tasks.join_next().await.is_some() {} };
        if tokio::time::timeout(requeue, wait_all).await.is_ok() {
            return;
        }
        for (id, attempt) in self.worker.running.cancel_all(CancelReason::Shutdown) {
            let lease = Lease {
                id,
                attempt,
                owner: &self.worker.owner,
            };
            match self.worker.store.requeue(lease).await {
                Ok(_) => tracing::warn!(job = %id, "re-queued a job that did not stop in time"),
                Err(e) => tracing::error!(job = %id, error = %e, "could not re-queue"),
            }
        }
        self.tasks.abort_all();
    }
}
