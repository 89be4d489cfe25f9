//! Shared state of the HTTP handlers.

use super::downloads::download_cache::DownloadCache;
use crate::auth::{AuthConfig, RateLimiter};
use crate::runner::engine::PlanEngine;
use crate::runner::worker::Worker;
use crate::store::Store;
use metrics_exporter_prometheus::PrometheusHandle;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tokio::sync::{Notify, watch};

/// What the HTTP layer is configured with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HttpConfig {
    /// Largest accepted request body [bytes] (larger: 413).
    pub max_body_bytes: usize,
    /// Queued jobs accepted before `POST /v1/jobs` answers 503.
    pub queue_capacity: u64,
    /// Memory for rendered downloads [bytes] (0: no cache).
    pub download_cache_bytes: u64,
    /// Longest a request may take until its answer starts (every route but the event stream).
    pub request_timeout: std::time::Duration,
}

/// Handle on everything the handlers need; cheap to clone.
#[derive(Clone)]
pub struct AppState(pub Arc<Shared>);

pub struct Shared {
    pub store: Store,
    pub engine: Arc<dyn PlanEngine>,
    pub worker: Arc<Worker>,
    /// Wakes an idle dispatcher when a job is queued.
    pub wake: Arc<Notify>,
    draining: AtomicBool,
    /// Becomes true when event streams must close (shutdown).
    closing: watch::Sender<bool>,
    pub config: HttpConfig,
    pub metrics: PrometheusHandle,
    /// Access control as resolved from the configuration (token digests only).
    pub auth: AuthConfig,
    pub limiter: RateLimiter,
    /// Rendered downloads of succeeded jobs.
    pub downloads: DownloadCache,
}

impl AppState {
    pub fn new(
        store: Store,
        engine: Arc<dyn PlanEngine>,
        worker: Arc<Worker>,
        wake: Arc<Notify>,
        config: HttpConfig,
        metrics: PrometheusHandle,
        auth: AuthConfig,
    ) -> Self {
        let downloads = DownloadCache::new(config.download_cache_bytes, worker.planned.clone());
        Self(Arc::new(Shared {
            store,
            engine,
            worker,
            wake,
            draining: AtomicBool::new(false),
            closing: watch::channel(false).0,
            config,
            metrics,
            limiter: RateLimiter::new(auth.rate_limit),
            downloads,
            auth,
        }))
    }

    /// Stop accepting jobs, fail readiness and close event streams.
    pub fn begin_draining(&self) {
        self.0.draining.store(true, Ordering::SeqCst);
        self.0.closing.send_replace(true);
    }

    pub fn is_draining(&self) -> bool {
        self.0.draining.load(Ordering::SeqCst)
    }

    /// Receiver that changes to true when event streams must close.
    pub fn closing(&self) -> watch::Receiver<bool> {
        self.0.closing.subscribe()
    }
}

impl std::ops::Deref for AppState {
    type Target = Shared;
    fn deref(&self) -> &Shared {
        &self.0
    }
}
