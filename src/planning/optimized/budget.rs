//! The job's time budget (`planner.time_budget_s`) as the optimizer's searches see it: one
//! clock for the whole job (the CPU time of its pool, or wall time), stage 1 stopping at
//! half the budget and stage 2 at all of it, and the record of the first search the budget
//! cut short. The budget is a safety cap on what a job may cost: iteration caps and
//! convergence rules end every search in normal operation, so a plan that is not cut is the
//! same bit for bit however long its searches took.

use super::report::{Truncation, TruncationReason};
use crate::job::OnTimeBudget;
use crate::optimize::{OptimizationResult, TerminationReason, WorkClock};
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

/// See the module documentation.
pub(super) struct JobBudget<'a> {
    clock: &'a dyn WorkClock,
    limit: Duration,
    on_cut: OnTimeBudget,
    cut: Mutex<Option<Truncation>>,
}

impl<'a> JobBudget<'a> {
    pub(super) fn new(clock: &'a dyn WorkClock, limit: Duration, on_cut: OnTimeBudget) -> Self {
        JobBudget {
            clock,
            limit,
            on_cut,
            cut: Mutex::new(None),
        }
    }

    /// What the job asks for when a search is cut.
    pub(super) fn on_cut(&self) -> OnTimeBudget {
        self.on_cut
    }

    pub(super) fn clock(&self) -> &'a dyn WorkClock {
        self.clock
    }

    /// Where stage `stage` (1 or 2) stops on [`Self::clock`]: stage 1 at half the budget,
    /// stage 2 at all of it.
    pub(super) fn limit(&self, stage: u8) -> Duration {
        if stage == 1 {
            self.limit / 2
        } else {
            self.limit
        }
    }

    /// Whether the budget of `stage` has run out.
    pub(super) fn exhausted(&self, stage: u8) -> bool {
        self.clock.elapsed() >= self.limit(stage)
    }

    /// Record a search of `stage` that the budget cut short, or that it left out.
    pub(super) fn record_cut(&self, stage: u8) {
        let used_s = self.clock.elapsed().as_secs_f64();
        let mut cut = self.cut.lock().unwrap_or_else(PoisonError::into_inner);
        match cut.as_mut() {
            Some(t) => t.searches += 1,
            None => {
                *cut = Some(Truncation {
                    reason: TruncationReason::TimeBudget,
                    stage,
                    budget_s: self.limit.as_secs_f64(),
                    clock: self.clock.kind(),
                    used_s,
                    searches: 1,
                })
            }
        }
    }

    /// Record `result` of a search of `stage` if the budget ended it.
    pub(super) fn note(&self, stage: u8, result: &OptimizationResult) {
        if result.termination == TerminationReason::TimeBudget {
            self.record_cut(stage);
        }
    }

    /// The first cut, with the number of searches cut; `None` when no search was cut.
    pub(super) fn truncation(&self) -> Option<Truncation> {
        self.cut
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::ClockKind;

    struct Fixed(Duration);
    impl WorkClock for Fixed {
        fn elapsed(&self) -> Duration {
            self.0
        }
        fn kind(&self) -> ClockKind {
            ClockKind::Cpu
        }
    }

    #[test]
    fn stage_1_stops_at_half_the_budget_and_stage_2_at_all_of_it() {
        let clock = Fixed(Duration::from_secs(6));
        let budget = JobBudget::new(&clock, Duration::from_secs(10), OnTimeBudget::Truncate);
        assert!(budget.exhausted(1));
        assert!(!budget.exhausted(2));
        assert_eq!(budget.truncation(), None);
    }

    #[test]
    fn the_first_cut_is_kept_and_later_ones_are_counted() {
        let clock = Fixed(Duration::from_secs(12));
        let budget = JobBudget::new(&clock, Duration::from_secs(10), OnTimeBudget::Truncate);
        budget.record_cut(2);
        budget.record_cut(1);
        let t = budget.truncation().unwrap();
        assert_eq!(
            (t.stage, t.searches, t.budget_s, t.used_s),
            (2, 2, 10.0, 12.0)
        );
        assert_eq!(t.clock, ClockKind::Cpu);
    }
}
