//! Parameters of the genetic solver and the choice of initial solution (5.6: C(i, F) and
//! C(i, R)).

use super::generation::GenerationPlan;
use super::variation::StepDistribution;
use serde::{Deserialize, Serialize};

/// Default `c_var` as a fraction of a variable's index range: 5 % (25 of 501 samples, so the
/// (4.19) step shrinks to 1 by `n_stop = 40`). The thesis gives no value.
pub const DEFAULT_VARIATION_FRACTION: f64 = 0.05;

/// Default expected number of variables a variation varies (see
/// [`SolverConfig::variables_per_variation`]): the textbook per-variable rate 1/n.
pub const DEFAULT_VARIABLES_PER_VARIATION: f64 = 1.0;

/// Where the search starts.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum InitialSolution {
    /// Every variable at its middle index — the thesis' C(i, F).
    #[default]
    Fixed,
    /// Every variable uniformly random, from stream `(seed, stage, segment, 0, 0)` — C(i, R).
    Random,
    /// Explicit 0-based indices (stage 2 starts from the stage-1 solution).
    Given(Vec<u32>),
}

/// Solver parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverConfig {
    pub plan: GenerationPlan,
    /// `c_var` of (4.19) as a fraction of each variable's current index range (≥ 0).
    pub variation_fraction: f64,
    /// Expected number of variables a variation child varies: each variable is varied with
    /// probability `min(1, k / variables)`, at least one always. `None` varies every
    /// variable at once, as (4.19) is printed; with several variables that rarely yields the
    /// single-variable move the last grid step needs (on a 4-variable quadratic the literal
    /// operator found the exact grid optimum in 1 of 40 seeds with the stage-2 plan), so the
    /// default varies one on average.
    pub variables_per_variation: Option<f64>,
    /// Distribution of a variation's offset within `[−step, step]`.
    pub step_distribution: StepDistribution,
}

impl SolverConfig {
    pub fn new(plan: GenerationPlan) -> Self {
        Self {
            plan,
            variation_fraction: DEFAULT_VARIATION_FRACTION,
            variables_per_variation: Some(DEFAULT_VARIABLES_PER_VARIATION),
            step_distribution: StepDistribution::default(),
        }
    }

    /// Per-variable variation probability for `dim` variables.
    pub fn variation_rate(&self, dim: usize) -> f64 {
        match self.variables_per_variation {
            None => 1.0,
            Some(k) => (k / dim.max(1) as f64).min(1.0),
        }
    }

    pub fn stage1() -> Self {
        Self::new(GenerationPlan::stage1())
    }

    pub fn stage2() -> Self {
        Self::new(GenerationPlan::stage2())
    }
}
