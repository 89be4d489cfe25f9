//! Why a run stopped, and the stopping parameters.

use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Why the executor stopped: `{"Converged": {"unchanged_iterations": n}}`,
/// `{"Stalled": {"iterations": n}}`, `"IterationCap"`, `"TimeBudget"` or `"Cancelled"`. Only
/// `Converged` and `Stalled` imply that the returned best is a feasible solution
/// (`OptimizationResult::is_feasible` tells for the others).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub enum TerminationReason {
    /// The best solution is feasible and was unchanged for `unchanged_iterations` (= n_stop)
    /// consecutive iterations — the thesis' stopping criterion (4.3.3).
    Converged { unchanged_iterations: u32 },
    /// The best solution is feasible and its cost fell by less than the stall rule's
    /// relative improvement ([`StallRule`]) over the last `iterations` iterations.
    Stalled { iterations: u32 },
    /// `n_max` iterations ran without convergence (or, with a penalized best,
    /// `n_max_infeasible`) — in the thesis' use, no feasible solution was found ("the
    /// algorithm has to stop searching after n_max iterations").
    IterationCap,
    /// A time budget ran out (checked after every iteration; at least one iteration
    /// always runs): the run was cut short.
    TimeBudget,
    /// The cancellation token was set (checked once per iteration, before it starts).
    Cancelled,
}

/// Default iteration cap. The thesis leaves `n_max` open (NOTES "left open").
pub const DEFAULT_N_MAX: u64 = 1_000;
/// The thesis' stopping criterion: 40 iterations with an unchanged feasible best.
pub const DEFAULT_N_STOP: u32 = 40;

/// Stopping parameters of the executor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExecutorConfig {
    /// Hard cap on iterations (the initial evaluation is iteration 0 and does not count).
    pub n_max: u64,
    /// Cap on iterations while no feasible candidate has been found, when higher than
    /// `n_max`: a run whose best is still penalized at `n_max` searches on up to this many
    /// (and stops at `n_max` as soon as its best is feasible). `None`: `n_max` alone.
    pub n_max_infeasible: Option<u64>,
    /// Unchanged iterations of a feasible best before the run has converged.
    pub n_stop: u32,
    /// Wall-clock budget of the run, if any.
    pub time_budget: Option<Duration>,
    /// Stop a feasible run whose cost no longer falls by a relative amount, if set.
    pub stall: Option<StallRule>,
}

/// A feasible run stops when its best cost has fallen by less than `relative_improvement`
/// of itself over the last `iterations` iterations: the search still creeps (a few grid
/// steps per iteration) but what is left cannot matter at that scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StallRule {
    pub iterations: u32,
    pub relative_improvement: f64,
}

impl Default for ExecutorConfig {
    fn default() -> Self {
        Self {
            n_max: DEFAULT_N_MAX,
            n_max_infeasible: None,
            n_stop: DEFAULT_N_STOP,
            time_budget: None,
            stall: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_stopping_criterion_is_the_thesis_40_iterations() {
        let c = ExecutorConfig::default();
        assert_eq!(
            (c.n_stop, c.n_max, c.time_budget),
            (40, DEFAULT_N_MAX, None)
        );
    }
}
