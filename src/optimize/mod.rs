//! Generic evolutionary optimizer engine — the genetic algorithm of the thesis (4.3.3 for
//! stage 1, 4.4.5 for stage 2, parameters in Appendix B) — in the style of `argmin`: a
//! [`Problem`] trait, a [`GeneticSolver`] with `init`/`next_iter`, and an [`Executor`] that
//! owns the stopping criteria and the observers.
//!
//! * Variables are grids of indices (4.18), **0-based** here ([`VariableSpec::value`]).
//! * Ranking (4.17)/(4.39)/(4.43) with graded penalties: any feasible candidate
//!   (`penalty == 0`) beats any penalized one, lower penalty wins among penalized, lower cost
//!   among feasible; NaN evaluations rank last ([`Evaluation::sanitized`]).
//! * A generation is data ([`GenerationPlan`], presets [`GenerationPlan::stage1`] and
//!   [`GenerationPlan::stage2`]); problem-specific children come from a
//!   [`SegmentCombiner`].
//! * Each generation is built and evaluated in parallel, by rayon's work stealing or, for a
//!   run of short generations ([`Executor::crew`]), by a crew of the pool's workers that
//!   stays with the run; child `k` of iteration `n` draws from
//!   [`seed_stream`]`(seed, stage, segment, n, k)` and results are ranked with ties broken
//!   by `k`, so the same problem and seed give a bit-identical result on any number of
//!   threads. A crew member that would wait for a generation's last child evaluates guesses
//!   at the next generation's children instead; a child bred with exactly a guessed
//!   candidate takes that evaluation, the one it would have computed.
//!
//! # Example
//!
//! ```
//! use mmplan::optimize::*;
//!
//! struct Bowl([VariableSpec; 2]);
//! impl Problem for Bowl {
//!     type Scratch = ();
//!     fn variables(&self) -> &[VariableSpec] { &self.0 }
//!     fn new_scratch(&self) {}
//!     fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
//!         Evaluation::feasible((x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2))
//!     }
//! }
//! let problem = Bowl([VariableSpec::new(-1.0, 1.0, 201); 2]);
//! let result = Executor::new(&problem, GeneticSolver::new(SolverConfig::stage2()))
//!     .stream(StreamKey::new(42, 2, 0))
//!     .run()
//!     .unwrap();
//! assert!(matches!(result.termination, TerminationReason::Converged { .. }));
//! assert_eq!(result.best.indices, vec![130, 80]);
//! ```

mod breed;
mod cancel;
mod clock;
mod config;
mod crew;
mod error;
mod evaluation;
mod executor;
mod generation;
mod memo;
mod observer;
mod operators;
mod population;
mod problem;
mod rng;
mod solver;
mod termination;
mod variables;
mod variation;

pub use cancel::{CancelReason, CancelToken};
pub use clock::{ClockKind, ThreadsCpuClock, WallClock, WorkClock};
pub use config::{
    DEFAULT_VARIABLES_PER_VARIATION, DEFAULT_VARIATION_FRACTION, InitialSolution, SolverConfig,
};
pub use error::OptimizeError;
pub use evaluation::{Evaluation, INVALID_PENALTY, SegmentScore};
pub use executor::{Executor, OptimizationResult};
pub use generation::{GenerationPlan, Operator, PlanEntry, STAGE2_MUTATION_PROBABILITY};
pub use observer::{HistoryEntry, HistoryRecorder, Observer};
pub use operators::{crossover, mutate, random_index, randomize};
pub use population::{GenerationView, Member};
pub use problem::{CombineRecipe, CombineTools, Problem, SegmentCombiner};
pub use rng::{
    StreamKey, bernoulli, mix_key, seed_stream, splitmix64, uniform_below, uniform_inclusive,
    unit_f64,
};
pub use solver::{GeneticSolver, IterationReport};
pub use termination::{
    DEFAULT_N_MAX, DEFAULT_N_STOP, ExecutorConfig, StallRule, TerminationReason,
};
pub use variables::{Candidate, SearchBounds, VariableSpec, check_variables, fill_values};
pub use variation::{StepDistribution, VariationContext, clamp_offset, variation_step, vary};

#[cfg(test)]
mod tests;
