//! Progress of a run: one [`HistoryEntry`] per iteration, handed to every [`Observer`]
//! (progress bars, job events, the built-in [`HistoryRecorder`]). Observers only watch:
//! nothing they see — the wall time included — feeds back into the search.

use serde::{Deserialize, Serialize};

/// The state after one iteration (iteration 0 is the initial solution).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct HistoryEntry {
    /// Iteration number, 0 for the initial solution.
    pub iteration: u64,
    /// Cost of the best-so-far (meaningful when not `penalized`), in the unit of the stage's
    /// cost.
    pub best_cost: f64,
    /// Penalty of the best-so-far (0 when feasible).
    pub best_penalty: f64,
    /// Whether the best-so-far is still penalized (no feasible solution known yet).
    pub penalized: bool,
    /// Problem evaluations since the start.
    pub evaluations: u64,
    /// Consecutive iterations without improvement (the thesis' n_same − 1).
    pub unchanged_iterations: u32,
    /// Wall time since the start of the run, in seconds. Informational only.
    pub elapsed_s: f64,
}

impl HistoryEntry {
    /// The entry with `elapsed_s` zeroed: what must be identical between two runs with the
    /// same problem and seed.
    pub fn without_time(mut self) -> Self {
        self.elapsed_s = 0.0;
        self
    }
}

/// Receives every history entry of a run, in order.
pub trait Observer {
    fn observe(&mut self, entry: &HistoryEntry);
}

impl<F: FnMut(&HistoryEntry)> Observer for F {
    fn observe(&mut self, entry: &HistoryEntry) {
        self(entry)
    }
}

/// Keeps every entry (the executor uses one for [`crate::optimize::OptimizationResult::history`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HistoryRecorder {
    pub entries: Vec<HistoryEntry>,
}

impl HistoryRecorder {
    pub fn new() -> Self {
        Self::default()
    }
}

impl Observer for HistoryRecorder {
    fn observe(&mut self, entry: &HistoryEntry) {
        self.entries.push(*entry);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(iteration: u64) -> HistoryEntry {
        HistoryEntry {
            iteration,
            best_cost: 1.0,
            best_penalty: 0.0,
            penalized: false,
            evaluations: 3,
            unchanged_iterations: 0,
            elapsed_s: 0.25,
        }
    }

    #[test]
    fn closures_and_the_recorder_see_every_entry_in_order() {
        let mut seen = Vec::new();
        {
            let mut closure = |e: &HistoryEntry| seen.push(e.iteration);
            let mut rec = HistoryRecorder::new();
            let observers: [&mut dyn Observer; 2] = [&mut closure, &mut rec];
            for o in observers {
                o.observe(&entry(0));
                o.observe(&entry(1));
            }
            assert_eq!(rec.entries.len(), 2);
            assert_eq!(rec.entries[1].iteration, 1);
        }
        assert_eq!(seen, vec![0, 1]);
        assert_eq!(entry(4).without_time().elapsed_s, 0.0);
    }
}
