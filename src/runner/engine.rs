//! The seam between the service and the planner: the service stores, queues and serves jobs;
//! a [`PlanEngine`] validates job documents and plans them. This file is on the numerical side
//! and imports neither axum nor sqlx.

use crate::job::{Job, JobLimits};
use crate::optimize::{CancelToken, WorkClock};
use crate::planning::{JobFailure, PlanControl, Progress, ProgressSink};
use crate::render::PlanRecord;
use crate::validation::ValidationErrors;
use std::sync::Arc;
use std::time::Duration;

/// The planner behind the service.
pub trait PlanEngine: Send + Sync + 'static {
    /// Parse and validate a job document (the JSON request body). `Err(Malformed)` → 400,
    /// `Err(Invalid)` → 422 listing field errors; `Ok` → the canonical job document to store
    /// (every default filled in) plus its seed.
    fn validate(&self, body: &[u8]) -> Result<ValidatedJob, EngineRejection>;
    /// Plan a validated job on the calling (rayon) thread, reporting progress and checking
    /// [`PlanContext::cancelled`] at least once per optimizer iteration. The record holds the
    /// job as planned and its result; every representation is rendered from it.
    fn plan(&self, job: &ValidatedJob, ctx: &PlanContext) -> Result<PlanRecord, PlanFailure>;
    /// The job of a canonical document this engine validated (to join a stored plan record
    /// with its job); an error names what no longer holds.
    fn stored_job(&self, document: &str) -> Result<Job, String> {
        Job::from_json_str(document, &JobLimits::NONE).map_err(|e| e.to_string())
    }
}

/// Limits a service applies to each job; the engine is built with them (`max_tasks` is
/// checked by `validate`) and the time budget is also enforced by the service's cancel token.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceLimits {
    pub max_tasks: usize,
    pub time_budget: Duration,
}

/// A job that passed validation.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidatedJob {
    /// The canonical job document: stored as is, once, and handed back to `plan`.
    pub document: Arc<str>,
    pub seed: u64,
    /// Planner name (e.g. `benchmark`, `optimizer`), used in metrics and dashboards.
    pub planner: String,
}

/// Why a body is not a job.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EngineRejection {
    /// Not parseable JSON (400), with where it stops being JSON.
    #[error("malformed job document: {0}")]
    Malformed(MalformedBody),
    /// Parseable but breaking rules (422).
    #[error("invalid job document: {0}")]
    Invalid(ValidationErrors),
}

/// A request body that is not JSON: what is wrong and, when known, where.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct MalformedBody {
    /// The description, ending in "at line L column C" when the position is known.
    pub message: String,
    pub position: Option<TextPosition>,
}

/// A position in a body's text: 1-based line, and column of the offending character counted
/// from 1 in bytes (0 when the line ends, or the body is empty, before it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TextPosition {
    pub line: usize,
    pub column: usize,
}

impl MalformedBody {
    /// A body with no known position (e.g. one that could not be read).
    pub fn new(message: impl Into<String>) -> Self {
        MalformedBody {
            message: message.into(),
            position: None,
        }
    }

    /// A body that is not JSON, at `line` and `column` as serde_json counts them.
    pub fn at(message: impl Into<String>, line: usize, column: usize) -> Self {
        MalformedBody {
            message: message.into(),
            position: Some(TextPosition { line, column }),
        }
    }

    /// A body that is not UTF-8, at its first invalid byte.
    pub fn not_utf8(body: &[u8], error: std::str::Utf8Error) -> Self {
        let valid = &body[..error.valid_up_to()];
        let line = 1 + valid.iter().filter(|&&b| b == b'\n').count();
        let line_start = valid.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let column = valid.len() - line_start + 1;
        MalformedBody::at(
            format!("body is not UTF-8 at line {line} column {column}"),
            line,
            column,
        )
    }
}

impl From<serde_json::Error> for MalformedBody {
    fn from(e: serde_json::Error) -> Self {
        MalformedBody::at(e.to_string(), e.line(), e.column())
    }
}

/// Why a job produced no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanFailure {
    /// The job fails: the failure as it is stored and served.
    #[error("{}", .0.summary())]
    Failed(Box<JobFailure>),
    #[error("cancelled")]
    Cancelled,
}

impl PlanFailure {
    /// An error inside the service.
    pub fn internal(detail: impl Into<String>) -> Self {
        PlanFailure::Failed(Box::new(JobFailure::internal(detail)))
    }
}

impl From<JobFailure> for PlanFailure {
    fn from(failure: JobFailure) -> Self {
        PlanFailure::Failed(Box::new(failure))
    }
}

/// What a running job sees of the service: a progress sink, a cancel token, its budget and
/// the clock its planner's time budget is measured on.
pub struct PlanContext {
    sink: Arc<dyn ProgressSink>,
    cancel: CancelToken,
    time_budget: Duration,
    clock: Option<Arc<dyn WorkClock>>,
}

impl PlanContext {
    pub fn new(sink: Arc<dyn ProgressSink>, cancel: CancelToken, time_budget: Duration) -> Self {
        Self {
            sink,
            cancel,
            time_budget,
            clock: None,
        }
    }
    /// The same context with `planner.time_budget_s` measured on `clock` (the CPU time of
    /// the job's pool) instead of wall time.
    pub fn with_clock(mut self, clock: Arc<dyn WorkClock>) -> Self {
        self.clock = Some(clock);
        self
    }
    /// A context that discards progress and is never cancelled (CLI use, tests).
    pub fn detached(time_budget: Duration) -> Self {
        struct Discard;
        impl ProgressSink for Discard {
            fn report(&self, _: &Progress) {}
        }
        Self::new(Arc::new(Discard), CancelToken::new(), time_budget)
    }
    pub fn report(&self, progress: &Progress) {
        self.sink.report(progress);
    }
    /// The planner's view of this context: its cancel token and progress sink.
    pub fn control(&self) -> PlanControl<'_> {
        PlanControl {
            cancel: Some(&self.cancel),
            progress: Some(self.sink.as_ref()),
            clock: self.clock.as_deref(),
            reach: None,
        }
    }
    /// True once the job should stop; the engine then returns `Err(PlanFailure::Cancelled)`.
    pub fn cancelled(&self) -> bool {
        self.cancel.is_cancelled()
    }
    pub fn cancel_token(&self) -> &CancelToken {
        &self.cancel
    }
    /// Wall-clock budget of the job; the service cancels it with `TimeBudget` when it runs out.
    pub fn time_budget(&self) -> Duration {
        self.time_budget
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_detached_context_is_never_cancelled() {
        let ctx = PlanContext::detached(Duration::from_secs(1));
        ctx.report(&Progress::default());
        assert!(!ctx.cancelled());
        assert!(!ctx.control().is_cancelled());
        assert_eq!(ctx.time_budget(), Duration::from_secs(1));
    }
}
