//! The cooperative cancellation token shared by the job owner (CLI, service) and every
//! optimizer run of the job. The executor checks it once per iteration, before the iteration
//! starts; the first reason set wins and stays.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

/// Why a job was asked to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum CancelReason {
    /// `POST /v1/jobs/{id}/cancel`.
    User = 1,
    /// The per-job time budget ran out.
    TimeBudget = 2,
    /// The service is shutting down; the job will be re-queued.
    Shutdown = 3,
    /// The worker no longer owns the job: its lease was taken over.
    LeaseLost = 4,
}

impl CancelReason {
    fn from_u8(value: u8) -> Option<Self> {
        match value {
            1 => Some(CancelReason::User),
            2 => Some(CancelReason::TimeBudget),
            3 => Some(CancelReason::Shutdown),
            4 => Some(CancelReason::LeaseLost),
            _ => None,
        }
    }
}

/// No reason set yet.
const NOT_CANCELLED: u8 = 0;

/// A cheap, clonable cancellation flag with its reason; every clone sees the same state.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicU8>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask the job to stop for `reason`. Only the first call sets the reason; later calls
    /// leave it unchanged.
    pub fn cancel(&self, reason: CancelReason) {
        let _ = self.0.compare_exchange(
            NOT_CANCELLED,
            reason as u8,
            Ordering::AcqRel,
            Ordering::Acquire,
        );
    }

    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Acquire) != NOT_CANCELLED
    }

    /// The reason of the first [`CancelToken::cancel`], `None` while not cancelled.
    pub fn reason(&self) -> Option<CancelReason> {
        CancelReason::from_u8(self.0.load(Ordering::Acquire))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cancelled_token_is_seen_by_every_clone() {
        let a = CancelToken::new();
        let b = a.clone();
        assert!(!b.is_cancelled());
        assert_eq!(b.reason(), None);
        a.cancel(CancelReason::TimeBudget);
        assert!(b.is_cancelled());
        assert_eq!(b.reason(), Some(CancelReason::TimeBudget));
    }

    #[test]
    fn the_first_reason_wins() {
        let token = CancelToken::new();
        token.cancel(CancelReason::User);
        token.cancel(CancelReason::Shutdown);
        assert_eq!(token.reason(), Some(CancelReason::User));
    }

    #[test]
    fn every_reason_reads_back() {
        for reason in [
            CancelReason::User,
            CancelReason::TimeBudget,
            CancelReason::Shutdown,
            CancelReason::LeaseLost,
        ] {
            let token = CancelToken::new();
            token.cancel(reason);
            assert_eq!(token.reason(), Some(reason));
        }
    }
}
