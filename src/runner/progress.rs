//! In-memory progress of the jobs this process runs: each running job has a `watch` channel
//! that its engine reports into (through [`JobProgress`]) and that event streams subscribe
//! to; the worker also reads the latest report to persist it with each heartbeat. Also the
//! registry of cancel tokens of running jobs.

use crate::optimize::{CancelReason, CancelToken};
use crate::planning::{Progress, ProgressSink};
use crate::store::JobId;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::watch;

/// Progress channel of one running job.
pub struct JobProgress {
    tx: watch::Sender<Option<Progress>>,
    evaluations: AtomicU64,
}

impl JobProgress {
    pub fn latest(&self) -> Option<Progress> {
        self.tx.borrow().clone()
    }
}

impl ProgressSink for JobProgress {
    /// A non-finite `best_cost` is dropped (it would be served as `null` and cannot be stored).
    fn report(&self, progress: &Progress) {
        let mut progress = progress.clone();
        if progress.best_cost.is_some_and(|c| !c.is_finite()) {
            progress.best_cost = None;
        }
        let before = self
            .evaluations
            .swap(progress.evaluations, Ordering::Relaxed);
        metrics::counter!("mmplan_evaluations_total")
            .increment(progress.evaluations.saturating_sub(before));
        self.tx.send_replace(Some(progress));
    }
}

struct Running {
    progress: Arc<JobProgress>,
    cancel: CancelToken,
    attempt: u32,
}

/// The jobs running in this process.
pub struct RunningJobs {
    jobs: Mutex<HashMap<JobId, Running>>,
    /// Bumped whenever a job starts or ends here (wakes event streams).
    changes: watch::Sender<u64>,
}

impl Default for RunningJobs {
    fn default() -> Self {
        Self {
            jobs: Mutex::default(),
            changes: watch::channel(0).0,
        }
    }
}

impl RunningJobs {
    pub fn new() -> Self {
        Self::default()
    }

    /// Register a claimed job; returns its progress sink and cancel token.
    pub fn start(&self, id: JobId, attempt: u32) -> (Arc<JobProgress>, CancelToken) {
        let (tx, _) = watch::channel(None);
        let progress = Arc::new(JobProgress {
            tx,
            evaluations: AtomicU64::new(0),
        });
        let cancel = CancelToken::new();
        let entry = Running {
            progress: progress.clone(),
            cancel: cancel.clone(),
            attempt,
        };
        self.lock().insert(id, entry);
        self.changes.send_modify(|n| *n += 1);
        (progress, cancel)
    }

    /// Forget a job that ended; its subscribers see the channel close.
    pub fn finish(&self, id: JobId) {
        self.lock().remove(&id);
        self.changes.send_modify(|n| *n += 1);
    }

    /// Changes whenever a job starts or ends in this process.
    pub fn changes(&self) -> watch::Receiver<u64> {
        self.changes.subscribe()
    }

    /// Follow the progress of `id` if this process runs it.
    pub fn subscribe(&self, id: JobId) -> Option<watch::Receiver<Option<Progress>>> {
        self.lock().get(&id).map(|r| r.progress.tx.subscribe())
    }

    /// Cancel `id` if it runs here; true if it did.
    pub fn cancel(&self, id: JobId, reason: CancelReason) -> bool {
        self.lock()
            .get(&id)
            .map(|r| r.cancel.cancel(reason))
            .is_some()
    }

    /// Cancel every running job; returns (id, attempt) of each.
    pub fn cancel_all(&self, reason: CancelReason) -> Vec<(JobId, u32)> {
        self.lock()
            .iter()
            .map(|(id, r)| {
                r.cancel.cancel(reason);
                (*id, r.attempt)
            })
            .collect()
    }

    pub fn len(&self) -> usize {
        self.lock().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<JobId, Running>> {
        // A panic while holding this lock cannot leave the map inconsistent.
        self.jobs.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subscribers_see_reports_and_the_end_of_a_job() {
        let jobs = RunningJobs::new();
        let id = JobId::new();
        let (sink, cancel) = jobs.start(id, 1);
        let mut rx = jobs.subscribe(id).unwrap();
        sink.report(&Progress {
            stage: crate::planning::Stage::StopOptimization,
            iteration: 3,
            ..Progress::default()
        });
        assert_eq!(rx.borrow_and_update().as_ref().unwrap().iteration, 3);
        assert!(jobs.cancel(id, CancelReason::User));
        assert_eq!(cancel.reason(), Some(CancelReason::User));
        jobs.finish(id);
        drop(sink);
        assert!(rx.has_changed().is_err());
        assert!(jobs.subscribe(id).is_none());
        assert!(!jobs.cancel(id, CancelReason::User));
    }

    #[test]
    fn a_non_finite_best_cost_is_not_reported() {
        let jobs = RunningJobs::new();
        let (sink, _) = jobs.start(JobId::new(), 1);
        sink.report(&Progress {
            best_cost: Some(f64::NAN),
            ..Progress::default()
        });
        assert_eq!(sink.latest().unwrap().best_cost, None);
    }
}
