//! Solver-level tests: combiner hook, search narrowing, evaluation accounting, input errors.

use super::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Three segments of two variables each; segment `s` costs `(x_2s − t_s)² + (x_2s+1 − t_s)²`.
struct Segmented {
    vars: Vec<VariableSpec>,
    targets: [f64; 3],
    combine_calls: AtomicUsize,
    evaluations: AtomicUsize,
    use_combiner: bool,
}

impl Segmented {
    fn new(use_combiner: bool) -> Self {
        Self {
            vars: vec![VariableSpec::new(0.0, 1.0, 101); 6],
            targets: [0.2, 0.5, 0.9],
            combine_calls: AtomicUsize::new(0),
            evaluations: AtomicUsize::new(0),
            use_combiner,
        }
    }
}

impl Problem for Segmented {
    type Scratch = Vec<SegmentScore>;
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) -> Self::Scratch {
        Vec::with_capacity(3)
    }
    fn evaluate(&self, x: &[f64], scratch: &mut Self::Scratch) -> Evaluation {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        scratch.clear();
        for (s, t) in self.targets.iter().enumerate() {
            let cost = (x[2 * s] - t).powi(2) + (x[2 * s + 1] - t).powi(2);
            scratch.push(SegmentScore { cost, penalty: 0.0 });
        }
        Evaluation::feasible(scratch.iter().map(|s| s.cost).sum()).with_segments(scratch.clone())
    }
    fn segments(&self) -> usize {
        3
    }
    fn combiner(&self) -> Option<&dyn SegmentCombiner> {
        self.use_combiner.then_some(self as &dyn SegmentCombiner)
    }
}

impl SegmentCombiner for Segmented {
    fn combine(
        &self,
        recipe: CombineRecipe,
        generation: &GenerationView<'_>,
        tools: &mut CombineTools<'_>,
        child: &mut [u32],
    ) -> bool {
        self.combine_calls.fetch_add(1, Ordering::Relaxed);
        let CombineRecipe::BestPerSegment { vary_paths } = recipe else {
            return false;
        };
        for s in 0..3 {
            let Some(best) = generation.best_for_segment(s) else {
                return false;
            };
            child[2 * s..2 * s + 2].copy_from_slice(&best.indices[2 * s..2 * s + 2]);
            if vary_paths {
                tools.vary(child, 2 * s + 1);
            }
        }
        true
    }
}

fn expected_best_per_segment(view: &GenerationView<'_>) -> Vec<u32> {
    // Independent: scan every member for the lowest cost of each segment (ties: better rank).
    let mut child = vec![0; 6];
    for s in 0..3 {
        let best = view
            .iter_ranked()
            .min_by(|a, b| {
                let ca = a.eval.segment_costs.as_ref().unwrap()[s].cost;
                let cb = b.eval.segment_costs.as_ref().unwrap()[s].cost;
                ca.total_cmp(&cb)
            })
            .unwrap();
        child[2 * s..2 * s + 2].copy_from_slice(&best.indices[2 * s..2 * s + 2]);
    }
    child
}

#[test]
fn the_combiner_builds_the_best_per_segment_child_from_the_previous_generation() {
    let p = Segmented::new(true);
    let mut solver = GeneticSolver::new(SolverConfig::stage1());
    solver
        .init(&p, &InitialSolution::Random, StreamKey::new(5, 1, 0), 40)
        .unwrap();
    for _ in 0..5 {
        let expected = expected_best_per_segment(&solver.generation().unwrap());
        solver.next_iter(&p).unwrap();
        let gen_now = solver.generation().unwrap();
        assert!(
            gen_now
                .iter_ranked()
                .any(|m| m.indices == expected.as_slice()),
            "no member equals the per-segment combination {expected:?}"
        );
    }
    // Eight Combine slots per iteration, five iterations.
    assert_eq!(p.combine_calls.load(Ordering::Relaxed), 40);
    assert_eq!(
        solver.evaluations() as usize,
        p.evaluations.load(Ordering::Relaxed)
    );
}

#[test]
fn without_a_combiner_the_stage1_plan_still_converges_to_the_grid_optimum() {
    let p = Segmented::new(false);
    let result = Executor::new(&p, GeneticSolver::new(SolverConfig::stage1()))
        .initial(InitialSolution::Random)
        .stream(StreamKey::new(11, 1, 0))
        .run()
        .unwrap();
    assert_eq!(result.best.indices, vec![20, 20, 50, 50, 90, 90]);
    assert_eq!(p.combine_calls.load(Ordering::Relaxed), 0);
}

#[test]
fn elites_and_duplicates_of_parents_are_not_evaluated_again() {
    let p = Segmented::new(true);
    let mut solver = GeneticSolver::new(SolverConfig::stage2());
    solver
        .init(&p, &InitialSolution::Fixed, StreamKey::new(1, 2, 0), 40)
        .unwrap();
    let mut total = 1;
    for _ in 0..30 {
        let r = solver.next_iter(&p).unwrap();
        assert!(r.evaluations <= 6, "the elite copy must not be evaluated");
        total += r.evaluations;
        assert_eq!(r.total_evaluations, total);
    }
    assert_eq!(total as usize, p.evaluations.load(Ordering::Relaxed));
}

/// One variable on [0, 1]; above 0.7 the candidate is penalized by its excess (graded), and
/// the search range is narrowed past every exceeding index (Appendix B's i_o+ reduction).
struct Limited {
    vars: [VariableSpec; 1],
}

impl Problem for Limited {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        if x[0] > 0.7 + 1e-12 {
            Evaluation::penalized(x[0] - 0.7)
        } else {
            Evaluation::feasible(1.0 - x[0])
        }
    }
    fn restrict_search(&self, idx: &[u32], x: &[f64], _: &Evaluation, b: &mut SearchBounds) {
        if x[0] > 0.7 + 1e-12 {
            b.exclude_from(0, idx[0]);
        }
    }
}

#[test]
fn narrowed_bounds_hold_for_every_later_candidate() {
    let p = Limited {
        vars: [VariableSpec::new(0.0, 1.0, 101)],
    };
    let mut solver = GeneticSolver::new(SolverConfig {
        variation_fraction: 0.3,
        ..SolverConfig::stage2()
    });
    solver
        .init(
            &p,
            &InitialSolution::Given(vec![95]),
            StreamKey::new(3, 2, 0),
            40,
        )
        .unwrap();
    assert_eq!(solver.bounds().unwrap().range(0), (0, 94));
    for _ in 0..60 {
        let before = solver.bounds().unwrap().clone();
        solver.next_iter(&p).unwrap();
        let gen_now = solver.generation().unwrap();
        for m in gen_now.iter_ranked() {
            let elite_of_infeasible_start = m.indices == [95];
            assert!(
                before.contains(m.indices) || elite_of_infeasible_start,
                "{:?}",
                m.indices
            );
        }
    }
    assert_eq!(solver.best().unwrap().indices, &[70]);
    let (lo, hi) = solver.bounds().unwrap().range(0);
    assert_eq!(lo, 0);
    assert!((70..94).contains(&hi), "hi = {hi}");
}

#[test]
fn bad_input_is_reported_with_field_names_and_misuse_is_an_error() {
    let p = Limited {
        vars: [VariableSpec::new(0.0, 1.0, 101)],
    };
    let mut solver = GeneticSolver::new(SolverConfig {
        variation_fraction: f64::NAN,
        ..SolverConfig::stage2()
    });
    assert_eq!(
        solver.next_iter(&p).unwrap_err(),
        OptimizeError::NotInitialized
    );
    let e = solver
        .init(
            &p,
            &InitialSolution::Given(vec![101]),
            StreamKey::default(),
            0,
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("solver.variation_fraction: must be finite and >= 0"),
        "{e}"
    );
    assert!(e.contains("n_stop: must be at least 1"), "{e}");
    assert!(
        e.contains("initial.indices[0]: must be at most 100 (samples - 1)"),
        "{e}"
    );
    let e = GeneticSolver::new(SolverConfig::stage2())
        .init(
            &p,
            &InitialSolution::Given(vec![1, 2]),
            StreamKey::default(),
            40,
        )
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("initial.indices: must have exactly 1 elements (has 2)"),
        "{e}"
    );
}

struct Dims(Vec<VariableSpec>);

impl Problem for Dims {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.0
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        Evaluation::feasible(x.iter().sum())
    }
}

#[test]
fn a_problem_whose_variables_change_mid_run_is_refused() {
    let a = Dims(vec![VariableSpec::new(0.0, 1.0, 11); 2]);
    let b = Dims(vec![VariableSpec::new(0.0, 1.0, 11); 3]);
    let mut solver = GeneticSolver::new(SolverConfig::stage2());
    solver
        .init(&a, &InitialSolution::Fixed, StreamKey::default(), 40)
        .unwrap();
    assert_eq!(
        solver.next_iter(&b).unwrap_err(),
        OptimizeError::VariablesChanged {
            expected: 2,
            found: 3
        }
    );
}

#[test]
fn the_literal_4_19_variation_still_converges_close_to_the_optimum() {
    // Every variable varied at once with a uniform offset, exactly as (4.19) is printed.
    let p = Segmented::new(false);
    let config = SolverConfig {
        variables_per_variation: None,
        step_distribution: StepDistribution::Uniform,
        ..SolverConfig::stage2()
    };
    let r = Executor::new(&p, GeneticSolver::new(config))
        .initial(InitialSolution::Random)
        .stream(StreamKey::new(2, 2, 0))
        .run()
        .unwrap();
    assert!(matches!(r.termination, TerminationReason::Converged { .. }));
    // Grid optimum cost is 0; the initial random cost is O(1).
    assert!(r.history[0].best_cost > 0.1, "{}", r.history[0].best_cost);
    assert!(r.best_eval.cost < 0.01, "{}", r.best_eval.cost);
}

/// Feasible only for `x ≥ threshold`; the penalty is the distance to it.
struct Threshold {
    vars: [VariableSpec; 1],
    threshold: f64,
}

impl Problem for Threshold {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        if x[0] >= self.threshold {
            Evaluation::feasible(x[0])
        } else {
            Evaluation::penalized(self.threshold - x[0])
        }
    }
}

fn run_threshold(threshold: f64, n_max: u64, n_max_infeasible: Option<u64>) -> OptimizationResult {
    run_threshold_with(
        threshold,
        ExecutorConfig {
            n_max,
            n_max_infeasible,
            ..Default::default()
        },
    )
}

fn run_threshold_with(threshold: f64, config: ExecutorConfig) -> OptimizationResult {
    let p = Threshold {
        vars: [VariableSpec::new(0.0, 1.0, 1001)],
        threshold,
    };
    Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .stream(StreamKey::new(3, 2, 0))
        .config(config)
        .run()
        .unwrap()
}

#[test]
fn a_feasible_run_that_improves_by_less_than_the_stall_rule_stops_stalled() {
    // Cost x ≥ 0 from the middle of [0, 1]: over any window it falls by less than 100 %.
    let rule = StallRule {
        iterations: 5,
        relative_improvement: 1.0,
    };
    let stalled = run_threshold_with(
        0.0,
        ExecutorConfig {
            stall: Some(rule),
            ..Default::default()
        },
    );
    assert!(stalled.is_feasible());
    assert_eq!(
        (stalled.iterations, stalled.termination),
        (5, TerminationReason::Stalled { iterations: 5 })
    );
    // Without the rule the same search runs on, through the same first iterations.
    let free = run_threshold_with(0.0, ExecutorConfig::default());
    assert!(free.iterations > 5);
    let untimed = |r: &OptimizationResult| -> Vec<HistoryEntry> {
        r.history[..=5].iter().map(|e| e.without_time()).collect()
    };
    assert_eq!(untimed(&stalled), untimed(&free));
    // A rule no improvement can meet stops the run only once its best stops changing.
    let strict = run_threshold_with(
        0.0,
        ExecutorConfig {
            stall: Some(StallRule {
                iterations: 5,
                relative_improvement: 0.0,
            }),
            ..Default::default()
        },
    );
    let last = &strict.history[strict.history.len() - 6..];
    assert!(last.iter().all(|e| e.best_cost == last[0].best_cost));
    assert!(strict.iterations > 5);
}

#[test]
fn a_penalized_run_never_stalls() {
    let r = run_threshold_with(
        2.0,
        ExecutorConfig {
            n_max: 20,
            stall: Some(StallRule {
                iterations: 1,
                relative_improvement: 1.0,
            }),
            ..Default::default()
        },
    );
    assert!(!r.is_feasible());
    assert_eq!(
        (r.iterations, r.termination),
        (20, TerminationReason::IterationCap)
    );
}

#[test]
fn a_penalized_run_searches_on_past_the_cap_and_stops_once_feasible() {
    // From the middle of the range, the (4.19) steps of 5 % need more than 3 iterations to
    // reach 0.95.
    let capped = run_threshold(0.95, 3, None);
    assert!(!capped.is_feasible());
    assert_eq!(
        (capped.iterations, capped.termination),
        (3, TerminationReason::IterationCap)
    );
    let on = run_threshold(0.95, 3, Some(300));
    assert!(on.is_feasible(), "{:?}", on.best_eval);
    assert!(
        on.iterations > 3 && on.iterations < 300,
        "{}",
        on.iterations
    );
    // It stops in the iteration that found the first feasible candidate.
    let first_feasible = on.history.iter().position(|e| !e.penalized).unwrap() as u64;
    assert_eq!(on.iterations, first_feasible);
    assert_eq!(on.termination, TerminationReason::IterationCap);
    // The same prefix as the capped run: searching on changes nothing before the cap.
    let untimed = |r: &OptimizationResult| -> Vec<HistoryEntry> {
        r.history[..=3].iter().map(|e| e.without_time()).collect()
    };
    assert_eq!(untimed(&on), untimed(&capped));
}

#[test]
fn a_run_that_never_finds_a_feasible_candidate_stops_at_the_higher_cap() {
    let r = run_threshold(2.0, 3, Some(25));
    assert!(!r.is_feasible());
    assert_eq!(
        (r.iterations, r.termination),
        (25, TerminationReason::IterationCap)
    );
    // A feasible run stops at n_max whatever the higher cap.
    let feasible = run_threshold(0.0, 3, Some(25));
    assert!(feasible.is_feasible());
    assert_eq!(feasible.iterations, 3);
}

#[test]
fn a_run_with_a_crew_is_bit_identical_to_one_without_on_any_number_of_threads() {
    let run = |threads: usize, crew: bool| {
        let p = Segmented::new(true);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let result = pool.install(|| {
            Executor::new(&p, GeneticSolver::new(SolverConfig::stage1()))
                .initial(InitialSolution::Random)
                .stream(StreamKey::new(5, 1, 0))
                .crew(crew)
                .run()
                .unwrap()
        });
        let mut result = result;
        // Wall-clock times are the only part that may differ.
        result.history.iter_mut().for_each(|e| e.elapsed_s = 0.0);
        (result, p.evaluations.load(Ordering::Relaxed))
    };
    let (reference, evaluations) = run(1, false);
    assert!(reference.iterations > 10);
    for (threads, crew) in [(1, true), (2, true), (3, true), (2, false)] {
        let (result, n) = run(threads, crew);
        assert_eq!(result, reference, "{threads} threads, crew {crew}");
        // Idle crew members also evaluate guesses at the next generation, right or wrong.
        if crew && threads > 1 {
            assert!(n >= evaluations, "{threads} threads, crew {crew}");
        } else {
            assert_eq!(n, evaluations, "{threads} threads, crew {crew}");
        }
        let bits = |r: &OptimizationResult| {
            r.history
                .iter()
                .map(|e| e.best_cost.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&result), bits(&reference));
    }
}
