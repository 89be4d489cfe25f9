//! Runs a [`GeneticSolver`] on a [`Problem`] until a stopping criterion holds (argmin's
//! `Executor`): convergence after `n_stop` unchanged feasible iterations, the iteration cap
//! `n_max` (`n_max_infeasible` while the best is penalized), a time budget, or a
//! cancellation token.
//!
//! Order of the checks per iteration: cancellation before the iteration starts; after it,
//! convergence, then the cap, then the budgets. Time only decides *when* to stop, never what
//! is searched, so a run that is not cut by a budget is bit-identical on any machine and
//! under any load. A budget is a safety cap: a run it stops ends in
//! [`TerminationReason::TimeBudget`], which the caller reports as a cut-short result.

use super::cancel::CancelToken;
use super::clock::WorkClock;
use super::config::InitialSolution;
use super::crew::Crew;
use super::error::OptimizeError;
use super::evaluation::Evaluation;
use super::observer::{HistoryEntry, HistoryRecorder, Observer};
use super::problem::Problem;
use super::rng::StreamKey;
use super::solver::{GeneticSolver, IterationReport};
use super::termination::{ExecutorConfig, TerminationReason};
use super::variables::Candidate;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// The outcome of a run. All numbers are finite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizationResult {
    /// Best candidate found (0-based indices).
    pub best: Candidate,
    /// Its variable values (4.18).
    pub best_x: Vec<f64>,
    pub best_eval: Evaluation,
    pub termination: TerminationReason,
    /// Generational iterations run (the initial evaluation is iteration 0 and not counted).
    pub iterations: u64,
    /// Problem evaluations, the initial one included.
    pub evaluations: u64,
    /// One entry per iteration, iteration 0 first.
    pub history: Vec<HistoryEntry>,
}

impl OptimizationResult {
    /// Whether the best candidate is feasible (penalty 0).
    pub fn is_feasible(&self) -> bool {
        self.best_eval.is_feasible()
    }
}

/// Drives one optimization run.
pub struct Executor<'a, P: Problem> {
    problem: &'a P,
    solver: GeneticSolver<P>,
    config: ExecutorConfig,
    initial: InitialSolution,
    key: StreamKey,
    budget: Option<(&'a dyn WorkClock, Duration)>,
    cancel: Option<CancelToken>,
    observers: Vec<Box<dyn Observer + 'a>>,
    crew: bool,
}

impl<'a, P: Problem> Executor<'a, P> {
    pub fn new(problem: &'a P, solver: GeneticSolver<P>) -> Self {
        Self {
            problem,
            solver,
            config: ExecutorConfig::default(),
            initial: InitialSolution::default(),
            key: StreamKey::default(),
            budget: None,
            cancel: None,
            observers: Vec::new(),
            crew: false,
        }
    }

    pub fn config(mut self, config: ExecutorConfig) -> Self {
        self.config = config;
        self
    }

    pub fn initial(mut self, initial: InitialSolution) -> Self {
        self.initial = initial;
        self
    }

    /// The random-stream identity `(seed, stage, segment)` of this run.
    pub fn stream(mut self, key: StreamKey) -> Self {
        self.key = key;
        self
    }

    /// A budget on another clock (e.g. a job's CPU time, [`super::ThreadsCpuClock`]): the
    /// run stops after the iteration at which `clock` reads `limit` or more. Checked
    /// besides [`ExecutorConfig::time_budget`] (wall time of this run).
    pub fn budget(mut self, clock: &'a dyn WorkClock, limit: Duration) -> Self {
        self.budget = Some((clock, limit));
        self
    }

    pub fn cancel_token(mut self, token: CancelToken) -> Self {
        self.cancel = Some(token);
        self
    }

    pub fn observer(mut self, observer: impl Observer + 'a) -> Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// Evaluate the generations with a [`Crew`] of the pool's workers that stays with the
    /// run instead of handing each generation to rayon afresh: for a run of short
    /// generations at the top of the pool (stage 1). A run nested in a parallel loop (a
    /// stage-2 segment) keeps rayon's work stealing, which shares the workers among the
    /// loop's runs. The result is the same either way, bit for bit. A run started outside a
    /// rayon pool uses work stealing too (a crew's caller evaluates children itself, and
    /// only pool workers own a scratch).
    pub fn crew(mut self, crew: bool) -> Self {
        self.crew = crew;
        self
    }

    /// Run to termination. Errors only for invalid input (variables, plan, configuration,
    /// initial solution); every field error is reported.
    pub fn run(self) -> Result<OptimizationResult, OptimizeError> {
        if self.crew && rayon::current_thread_index().is_some() {
            Crew::with(|crew| self.run_on(Some(crew)))
        } else {
            self.run_on(None)
        }
    }

    fn run_on(mut self, crew: Option<&Crew>) -> Result<OptimizationResult, OptimizeError> {
        let start = Instant::now();
        let deadline = self.config.time_budget.and_then(|b| start.checked_add(b));
        let budget = self.budget;
        let out_of_time = || {
            deadline.is_some_and(|d| Instant::now() >= d)
                || budget.is_some_and(|(clock, limit)| clock.elapsed() >= limit)
        };
        if self.config.n_max == 0 {
            let mut v = crate::validation::Validator::new();
            v.fail("executor.n_max", "must be at least 1");
            return Err(v.finish(()).unwrap_err().into());
        }
        let n_stop = self.config.n_stop;
        let report = self
            .solver
            .init(self.problem, &self.initial, self.key, n_stop)?;
        let mut history = HistoryRecorder::new();
        self.publish(&report, start, &mut history);

        // The feasible best costs of the last `stall.iterations` iterations, oldest first.
        let mut recent: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
        if report.best_penalty == 0.0 {
            recent.push_back(report.best_cost);
        }
        let termination = loop {
            if self.cancel.as_ref().is_some_and(CancelToken::is_cancelled) {
                break TerminationReason::Cancelled;
            }
            let report = self.solver.next_iter_on(self.problem, crew)?;
            self.publish(&report, start, &mut history);
            let feasible = report.best_penalty == 0.0;
            if feasible && report.unchanged_iterations >= n_stop {
                break TerminationReason::Converged {
                    unchanged_iterations: report.unchanged_iterations,
                };
            }
            if let Some(rule) = self.config.stall {
                if feasible {
                    recent.push_back(report.best_cost);
                    if recent.len() > rule.iterations as usize + 1 {
                        recent.pop_front();
                    }
                    let oldest = recent[0];
                    if recent.len() > rule.iterations as usize
                        && oldest - report.best_cost <= rule.relative_improvement * oldest.abs()
                    {
                        break TerminationReason::Stalled {
                            iterations: rule.iterations,
                        };
                    }
                } else {
                    recent.clear();
                }
            }
            let cap = if feasible {
                self.config.n_max
            } else {
                self.config
                    .n_max_infeasible
                    .map_or(self.config.n_max, |n| n.max(self.config.n_max))
            };
            if report.iteration >= cap {
                break TerminationReason::IterationCap;
            }
            if out_of_time() {
                break TerminationReason::TimeBudget;
            }
        };

        let best = self.solver.best().expect("initialized");
        let result = OptimizationResult {
            best: Candidate::new(best.indices.to_vec()),
            best_x: best.x.to_vec(),
            best_eval: best.eval.clone(),
            termination,
            iterations: self.solver.iteration(),
            evaluations: self.solver.evaluations(),
            history: history.entries,
        };
        tracing::debug!(
            stage = self.key.stage,
            segment = self.key.segment,
            ?termination,
            iterations = result.iterations,
            evaluations = result.evaluations,
            cost = result.best_eval.cost,
            penalty = result.best_eval.penalty,
            "optimization finished"
        );
        Ok(result)
    }

    fn publish(&mut self, r: &IterationReport, start: Instant, history: &mut HistoryRecorder) {
        let entry = HistoryEntry {
            iteration: r.iteration,
            best_cost: r.best_cost,
            best_penalty: r.best_penalty,
            penalized: r.best_penalty != 0.0,
            evaluations: r.total_evaluations,
            unchanged_iterations: r.unchanged_iterations,
            elapsed_s: start.elapsed().as_secs_f64(),
        };
        history.observe(&entry);
        for o in &mut self.observers {
            o.observe(&entry);
        }
    }
}
