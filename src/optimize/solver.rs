//! The genetic algorithm of 4.3.3 / 4.4.5 as an argmin-style solver: [`GeneticSolver::init`]
//! evaluates the initial solution (iteration 0), each [`GeneticSolver::next_iter`] breeds and
//! evaluates one generation and keeps the best distinct candidates as the next parents. The
//! [`crate::optimize::Executor`] decides when to stop.

use super::breed::{BreedContext, ScratchPool, breed_generation, evaluate_one};
use super::config::{InitialSolution, SolverConfig};
use super::crew::Crew;
use super::error::OptimizeError;
use super::evaluation::Evaluation;
use super::generation::Operator;
use super::memo::EvaluationMemo;
use super::operators::randomize;
use super::population::{GenerationView, Member, Population};
use super::problem::Problem;
use super::rng::StreamKey;
use super::variables::{SearchBounds, VariableSpec, check_variables, fill_values};
use super::variation::VariationContext;
use crate::validation::Validator;
use serde::{Deserialize, Serialize};

/// What one iteration did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IterationReport {
    /// 0 for the initial solution, then 1, 2, …
    pub iteration: u64,
    /// Problem evaluations in this iteration.
    pub evaluations: u64,
    /// Problem evaluations since `init`.
    pub total_evaluations: u64,
    /// Whether the best-so-far improved strictly in this iteration.
    pub improved: bool,
    /// Consecutive iterations without improvement of the best-so-far.
    pub unchanged_iterations: u32,
    pub best_cost: f64,
    pub best_penalty: f64,
}

struct State {
    key: StreamKey,
    n_stop: u32,
    dim: usize,
    bounds: SearchBounds,
    prev: Population,
    cur: Population,
    best: Population,
    unchanged: u32,
    iteration: u64,
    evaluations: u64,
    memo: EvaluationMemo,
}

/// The genetic algorithm. Generic over the problem only for its scratch type.
pub struct GeneticSolver<P: Problem> {
    config: SolverConfig,
    ops: Vec<Operator>,
    state: Option<State>,
    scratch: ScratchPool<P::Scratch>,
}

impl<P: Problem> GeneticSolver<P> {
    pub fn new(config: SolverConfig) -> Self {
        let ops = config.plan.expand();
        Self {
            config,
            ops,
            state: None,
            scratch: ScratchPool::new(),
        }
    }

    pub fn config(&self) -> &SolverConfig {
        &self.config
    }

    /// Validate everything, evaluate the initial solution (iteration 0) and make it the only
    /// parent. `n_stop` is the stopping criterion the (4.19) step is scaled by.
    pub fn init(
        &mut self,
        problem: &P,
        initial: &InitialSolution,
        key: StreamKey,
        n_stop: u32,
    ) -> Result<IterationReport, OptimizeError> {
        let specs = problem.variables();
        let start = self.check(specs, initial, n_stop)?;
        let dim = specs.len();
        let bounds = SearchBounds::full(specs);
        let mut pop = Population::new(dim, self.ops.len().max(1));
        pop.set_len(1);
        match (initial, start) {
            (InitialSolution::Random, _) => {
                randomize(&mut key.stream(0, 0), &bounds, &mut pop.indices[..dim]);
            }
            (_, indices) => pop.indices[..dim].copy_from_slice(&indices),
        }
        fill_values(specs, &pop.indices[..dim], &mut pop.x[..dim]);
        self.scratch.ensure(rayon::current_num_threads());
        pop.evals[0] = evaluate_one(problem, &self.scratch, &pop.x[..dim]);
        pop.evaluated[0] = true;
        let mut state = State {
            key,
            n_stop,
            dim,
            bounds,
            cur: pop.clone(),
            best: pop.clone(),
            prev: pop,
            unchanged: 0,
            iteration: 0,
            evaluations: 1,
            memo: EvaluationMemo::new(),
        };
        state.memo.record(&state.prev);
        state.best.rank(1, 0);
        Self::finish_generation(problem, &mut state, self.config.plan.keep, true);
        self.state = Some(state);
        Ok(self.report(1, true))
    }

    /// Breed, evaluate and rank one generation.
    pub fn next_iter(&mut self, problem: &P) -> Result<IterationReport, OptimizeError> {
        self.next_iter_on(problem, None)
    }

    /// [`Self::next_iter`], the children evaluated by `crew` if given.
    pub(crate) fn next_iter_on(
        &mut self,
        problem: &P,
        crew: Option<&Crew>,
    ) -> Result<IterationReport, OptimizeError> {
        let state = self.state.as_mut().ok_or(OptimizeError::NotInitialized)?;
        let found = problem.variables().len();
        if found != state.dim {
            return Err(OptimizeError::VariablesChanged {
                expected: state.dim,
                found,
            });
        }
        state.iteration += 1;
        self.scratch.ensure(rayon::current_num_threads());
        let ctx = BreedContext {
            problem,
            combiner: problem.combiner(),
            ops: &self.ops,
            prev: state.prev.view(),
            bounds: &state.bounds,
            variation: VariationContext {
                unchanged: state.unchanged,
                n_stop: state.n_stop,
                fraction: self.config.variation_fraction,
                penalized: !state.best.evals[0].is_feasible(),
                rate: self.config.variation_rate(state.dim),
                distribution: self.config.step_distribution,
            },
            key: state.key,
            iteration: state.iteration,
            scratch: &self.scratch,
            memo: &state.memo,
        };
        breed_generation(&ctx, &mut state.cur, crew);
        std::mem::swap(&mut state.prev, &mut state.cur);
        state.memo.record(&state.prev);
        let evaluations = state.prev.evaluated[..state.prev.len]
            .iter()
            .filter(|&&e| e)
            .count();
        state.evaluations += evaluations as u64;
        let improved = Self::finish_generation(problem, state, self.config.plan.keep, false);
        Ok(self.report(evaluations as u64, improved))
    }

    /// Narrow the bounds, rank `prev` and update the best-so-far; returns whether it improved.
    fn finish_generation(problem: &P, state: &mut State, keep: usize, first: bool) -> bool {
        let pop = &state.prev;
        for k in 0..pop.len {
            if pop.evaluated[k] {
                let (idx, x) = (pop.indices_of(k), pop.x_of(k));
                problem.restrict_search(idx, x, &pop.evals[k], &mut state.bounds);
            }
        }
        state.prev.rank(keep, problem.segments());
        let top = state.prev.order[0];
        let improved = first || state.prev.evals[top].is_better_than(&state.best.evals[0]);
        if improved {
            let dim = state.dim;
            state.best.indices[..dim].copy_from_slice(state.prev.indices_of(top));
            state.best.x[..dim].copy_from_slice(state.prev.x_of(top));
            state.best.evals[0].clone_from(&state.prev.evals[top]);
            state.unchanged = 0;
        } else {
            state.unchanged = state.unchanged.saturating_add(1);
        }
        improved
    }

    fn report(&self, evaluations: u64, improved: bool) -> IterationReport {
        let s = self.state.as_ref().expect("initialized");
        let best = &s.best.evals[0];
        IterationReport {
            iteration: s.iteration,
            evaluations,
            total_evaluations: s.evaluations,
            improved,
            unchanged_iterations: s.unchanged,
            best_cost: best.cost,
            best_penalty: best.penalty,
        }
    }

    /// Check the inputs; returns the start indices (unused for `Random`).
    fn check(
        &self,
        specs: &[VariableSpec],
        initial: &InitialSolution,
        n_stop: u32,
    ) -> Result<Vec<u32>, OptimizeError> {
        check_variables(specs)?;
        self.config.plan.check()?;
        let mut v = Validator::new();
        let f = self.config.variation_fraction;
        v.check(
            f.is_finite() && f >= 0.0,
            "solver.variation_fraction",
            "must be finite and >= 0",
        );
        if let Some(k) = self.config.variables_per_variation {
            let ok = k.is_finite() && k > 0.0;
            v.check(
                ok,
                "solver.variables_per_variation",
                "must be finite and > 0",
            );
        }
        v.check(n_stop >= 1, "n_stop", "must be at least 1");
        let start = match initial {
            InitialSolution::Given(idx) => {
                if v.length("initial.indices", idx.len(), specs.len()) {
                    for (i, (&k, s)) in idx.iter().zip(specs).enumerate() {
                        let rule = format!("must be at most {} (samples - 1)", s.max_index());
                        v.check(k <= s.max_index(), format!("initial.indices[{i}]"), rule);
                    }
                }
                idx.clone()
            }
            _ => specs.iter().map(VariableSpec::mid_index).collect(),
        };
        Ok(v.finish(start)?)
    }

    fn state(&self) -> Option<&State> {
        self.state.as_ref()
    }

    /// The best candidate found so far.
    pub fn best(&self) -> Option<Member<'_>> {
        self.state().map(|s| s.best.view().parent(0))
    }

    /// The last evaluated generation, ranked.
    pub fn generation(&self) -> Option<GenerationView<'_>> {
        self.state().map(|s| s.prev.view())
    }

    /// The current search range of every variable.
    pub fn bounds(&self) -> Option<&SearchBounds> {
        self.state().map(|s| &s.bounds)
    }

    pub fn iteration(&self) -> u64 {
        self.state().map_or(0, |s| s.iteration)
    }

    pub fn evaluations(&self) -> u64 {
        self.state().map_or(0, |s| s.evaluations)
    }

    pub fn unchanged_iterations(&self) -> u32 {
        self.state().map_or(0, |s| s.unchanged)
    }

    /// The best evaluation so far.
    pub fn best_eval(&self) -> Option<&Evaluation> {
        self.state().map(|s| &s.best.evals[0])
    }
}
