//! End-to-end tests of the optimizer engine on synthetic problems.

use mmplan::optimize::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Separable quadratic `Σ w_i (x_i − t_i)²` over indexed variables.
struct Quadratic {
    vars: Vec<VariableSpec>,
    targets: Vec<f64>,
    weights: Vec<f64>,
}

impl Quadratic {
    fn new(dim: usize, samples: u32) -> Self {
        Self {
            vars: (0..dim)
                .map(|i| VariableSpec::new(-2.0 - i as f64, 3.0 + 0.5 * i as f64, samples))
                .collect(),
            // Off-grid targets, so the grid optimum is a rounding decision.
            targets: (0..dim).map(|i| 0.123_456 + 0.377 * i as f64).collect(),
            weights: (0..dim).map(|i| 1.0 + i as f64).collect(),
        }
    }
}

impl Problem for Quadratic {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        let c = x.iter().zip(&self.targets).zip(&self.weights);
        Evaluation::feasible(1.0 + c.map(|((x, t), w)| w * (x - t).powi(2)).sum::<f64>())
    }
}

fn run<P: Problem>(
    p: &P,
    config: SolverConfig,
    initial: InitialSolution,
    seed: u64,
) -> OptimizationResult {
    Executor::new(p, GeneticSolver::new(config))
        .initial(initial)
        .stream(StreamKey::new(seed, 2, 0))
        .run()
        .unwrap()
}

/// Brute force: the grid index nearest each target, by scanning every sample.
fn grid_optimum(p: &Quadratic) -> Vec<u32> {
    p.vars
        .iter()
        .zip(&p.targets)
        .map(|(s, t)| {
            (0..s.samples)
                .min_by(|&a, &b| (s.value(a) - t).abs().total_cmp(&(s.value(b) - t).abs()))
                .unwrap()
        })
        .collect()
}

#[test]
fn a_separable_quadratic_converges_to_the_exact_grid_optimum() {
    let p = Quadratic::new(4, 501);
    let expected = grid_optimum(&p);
    let configs = [SolverConfig::stage2(), SolverConfig::stage1()];
    for (config, seed) in configs
        .iter()
        .flat_map(|c| (0..6).map(move |s| (c.clone(), s)))
    {
        let r = run(&p, config, InitialSolution::Random, seed);
        assert!(matches!(
            r.termination,
            TerminationReason::Converged {
                unchanged_iterations: 40
            }
        ));
        assert_eq!(r.best.indices, expected, "seed {seed}");
        assert_eq!(r.best_x, r.best.values(&p.vars));
        assert_eq!(r.history.len() as u64, r.iterations + 1);
        // The best-so-far never gets worse.
        assert!(
            r.history
                .windows(2)
                .all(|w| w[1].best_cost <= w[0].best_cost)
        );
    }
}

/// Feasible only in the box `[0.60, 0.62]³` of `[0, 1]³` (≈ 1 in 90 000 random candidates).
/// Outside it the penalty is 1000 plus the distance to the box: graded, so the ranking can
/// lead the search in.
struct NarrowBox {
    vars: Vec<VariableSpec>,
}

impl Problem for NarrowBox {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        let outside: f64 = x
            .iter()
            .map(|&v| (0.60 - v).max(0.0) + (v - 0.62).max(0.0))
            .sum();
        if outside > 0.0 {
            Evaluation::penalized(1000.0 + outside)
        } else {
            Evaluation::feasible(x.iter().map(|v| (v - 0.605).powi(2)).sum())
        }
    }
}

#[test]
fn graded_penalties_lead_from_a_penalized_start_into_a_narrow_feasible_region() {
    let p = NarrowBox {
        vars: vec![VariableSpec::new(0.0, 1.0, 501); 3],
    };
    let r = run(&p, SolverConfig::stage2(), InitialSolution::Fixed, 7);
    assert!(
        r.history[0].penalized,
        "the mid-range start is outside the box"
    );
    assert!(r.is_feasible(), "{:?}", r.best_eval);
    assert!(
        r.best_x.iter().all(|v| (0.60..=0.62).contains(v)),
        "{:?}",
        r.best_x
    );
    // 0.605 lies between grid points 0.604 (302) and 0.606 (303): equal distance, ties to
    // whichever was found first — either is the optimum.
    assert!(
        r.best.indices.iter().all(|i| *i == 302 || *i == 303),
        "{:?}",
        r.best.indices
    );
}

/// A smooth, non-separable valley on four variables.
struct Valley {
    vars: Vec<VariableSpec>,
}

impl Problem for Valley {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        let mut c = 10.0;
        for w in x.windows(2) {
            c += 0.5 * (w[1] - 0.8 * w[0]).powi(2) + 0.2 * (w[0] - 0.3).powi(2);
        }
        Evaluation::feasible(c + (x[3] + 0.4).powi(2))
    }
}

#[test]
fn fixed_and_random_initial_solutions_end_within_one_percent() {
    let p = Valley {
        vars: vec![VariableSpec::new(-1.5, 1.5, 501); 4],
    };
    let fixed = run(&p, SolverConfig::stage2(), InitialSolution::Fixed, 3);
    let random = run(&p, SolverConfig::stage2(), InitialSolution::Random, 3);
    let (f, r) = (fixed.best_eval.cost, random.best_eval.cost);
    assert!(((f - r) / f).abs() < 0.01, "C(i,F) = {f}, C(i,R) = {r}");
    assert_ne!(fixed.history[0].best_cost, random.history[0].best_cost);
}

/// A problem that exercises every path: NaN regions, segment scores, a combiner, search
/// narrowing, and uneven work so threads finish in varying order.
struct Busy {
    vars: Vec<VariableSpec>,
}

impl Problem for Busy {
    type Scratch = Vec<f64>;
    fn variables(&self) -> &[VariableSpec] {
        &self.vars
    }
    fn new_scratch(&self) -> Vec<f64> {
        vec![0.0; 64]
    }
    fn evaluate(&self, x: &[f64], scratch: &mut Vec<f64>) -> Evaluation {
        let spin = ((x[0] * 1e3).abs() as usize % 7) * 2_000;
        let mut acc = 0.0f64;
        for k in 0..spin {
            acc += ((k as f64) * 1e-3).sin();
        }
        scratch[0] = acc;
        if x[1] > 0.9 {
            return Evaluation::feasible(f64::NAN);
        }
        let segs: Vec<SegmentScore> = x
            .chunks(2)
            .map(|c| {
                let over = (c[0] + c[1] - 1.2).max(0.0);
                SegmentScore {
                    cost: (c[0] - 0.3).powi(2) + (c[1] - 0.6).powi(2),
                    penalty: if over > 0.0 { 10.0 + over } else { 0.0 },
                }
            })
            .collect();
        let penalty: f64 = segs.iter().map(|s| s.penalty).sum();
        let cost: f64 = segs.iter().map(|s| s.cost).sum::<f64>() + 1e-12 * acc.abs();
        Evaluation {
            cost,
            penalty,
            segment_costs: Some(segs),
        }
    }
    fn segments(&self) -> usize {
        self.vars.len() / 2
    }
    fn combiner(&self) -> Option<&dyn SegmentCombiner> {
        Some(self)
    }
    fn restrict_search(&self, idx: &[u32], x: &[f64], e: &Evaluation, b: &mut SearchBounds) {
        if e.penalty > 0.0 && x[0] > 0.95 {
            b.exclude_from(0, idx[0]);
        }
    }
}

impl SegmentCombiner for Busy {
    fn combine(
        &self,
        recipe: CombineRecipe,
        g: &GenerationView<'_>,
        t: &mut CombineTools<'_>,
        child: &mut [u32],
    ) -> bool {
        if !matches!(recipe, CombineRecipe::BestPerSegment { .. }) {
            return false;
        }
        for s in 0..g.segments() {
            let Some(m) = g.best_for_segment(s) else {
                return false;
            };
            child[2 * s..2 * s + 2].copy_from_slice(&m.indices[2 * s..2 * s + 2]);
            t.vary(child, 2 * s);
        }
        true
    }
}

fn fingerprint(r: &OptimizationResult) -> String {
    let mut r = r.clone();
    r.history = r.history.iter().map(|h| h.without_time()).collect();
    serde_json::to_string(&r).unwrap()
}

#[test]
fn the_same_seed_gives_bit_identical_results_on_one_and_two_threads() {
    let p = Busy {
        vars: vec![VariableSpec::new(0.0, 1.0, 1001); 6],
    };
    let run_on = |threads: usize, plan: fn() -> SolverConfig| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run(&p, plan(), InitialSolution::Random, 99))
    };
    for plan in [
        SolverConfig::stage1 as fn() -> SolverConfig,
        SolverConfig::stage2,
    ] {
        let one = run_on(1, plan);
        let two = run_on(2, plan);
        assert!(one.iterations > 5);
        assert_eq!(fingerprint(&one), fingerprint(&two));
        assert!(
            !fingerprint(&one).contains("null"),
            "no NaN may reach the result"
        );
    }
    // A different seed must change the search (otherwise the test above proves nothing).
    let other = run(&p, SolverConfig::stage2(), InitialSolution::Random, 100);
    assert_ne!(
        fingerprint(&run_on(2, SolverConfig::stage2)),
        fingerprint(&other)
    );
}

#[test]
fn cancelling_from_the_observer_stops_within_one_iteration() {
    let p = Quadratic::new(3, 501);
    let token = CancelToken::new();
    let t = token.clone();
    let r = Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .cancel_token(token)
        .observer(move |e: &HistoryEntry| {
            if e.iteration == 3 {
                t.cancel(CancelReason::User);
            }
        })
        .run()
        .unwrap();
    assert_eq!(r.termination, TerminationReason::Cancelled);
    assert!(r.iterations <= 4 && r.iterations >= 3, "{}", r.iterations);
}

#[test]
fn a_zero_time_budget_stops_after_the_first_iteration() {
    let p = Quadratic::new(3, 501);
    let r = Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .config(ExecutorConfig {
            time_budget: Some(Duration::ZERO),
            ..Default::default()
        })
        .run()
        .unwrap();
    assert_eq!(r.termination, TerminationReason::TimeBudget);
    assert_eq!(r.iterations, 1);
    assert_eq!(r.history.len(), 2);
}

/// Constant cost: nothing can improve, so the run converges after exactly n_stop iterations.
struct Flat(Vec<VariableSpec>, AtomicU64);

impl Problem for Flat {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.0
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, _: &[f64], _: &mut ()) -> Evaluation {
        self.1.fetch_add(1, Ordering::Relaxed);
        Evaluation::feasible(5.0)
    }
}

#[test]
fn an_unchanged_feasible_best_converges_after_n_stop_iterations() {
    let p = Flat(vec![VariableSpec::new(0.0, 1.0, 101); 2], AtomicU64::new(0));
    let r = Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .config(ExecutorConfig {
            n_stop: 7,
            ..Default::default()
        })
        .run()
        .unwrap();
    assert_eq!(
        r.termination,
        TerminationReason::Converged {
            unchanged_iterations: 7
        }
    );
    assert_eq!(r.iterations, 7);
    assert_eq!(r.evaluations, p.1.load(Ordering::Relaxed));
    assert_eq!(r.best.indices, vec![50, 50], "ties keep the incumbent");
}

/// NaN wherever x0 > 0.5 while the smooth part keeps pulling towards x0 = 0.8. Both NaN
/// signs occur (x86 produces the negative one for 0/0), and NaN penalties too.
struct NanCliff(Vec<VariableSpec>);

impl Problem for NanCliff {
    type Scratch = ();
    fn variables(&self) -> &[VariableSpec] {
        &self.0
    }
    fn new_scratch(&self) {}
    fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
        if x[0] > 0.7 {
            Evaluation::feasible(-f64::NAN)
        } else if x[0] > 0.6 {
            Evaluation {
                cost: 0.0,
                penalty: -f64::NAN,
                segment_costs: None,
            }
        } else if x[0] > 0.5 {
            Evaluation::feasible(f64::NAN)
        } else {
            Evaluation::feasible((x[0] - 0.8).powi(2) + (x[1] - 0.1).powi(2))
        }
    }
}

#[test]
fn nan_candidates_never_become_best_and_nothing_panics() {
    let p = NanCliff(vec![VariableSpec::new(0.0, 1.0, 101); 2]);
    let r = run(&p, SolverConfig::stage2(), InitialSolution::Random, 5);
    assert!(r.is_feasible() && r.best_eval.cost.is_finite());
    assert_eq!(r.best.indices, vec![50, 10]);
    assert!(
        r.history
            .iter()
            .all(|h| h.best_cost.is_finite() && !h.penalized || h.iteration == 0)
    );

    // Everything NaN: the run ends at the cap with the worst finite penalty, no panic.
    struct AllNan(Vec<VariableSpec>);
    impl Problem for AllNan {
        type Scratch = ();
        fn variables(&self) -> &[VariableSpec] {
            &self.0
        }
        fn new_scratch(&self) {}
        fn evaluate(&self, _: &[f64], _: &mut ()) -> Evaluation {
            Evaluation {
                cost: f64::NAN,
                penalty: f64::NAN,
                segment_costs: None,
            }
        }
    }
    let p = AllNan(vec![VariableSpec::new(0.0, 1.0, 11)]);
    let r = Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .config(ExecutorConfig {
            n_max: 20,
            ..Default::default()
        })
        .run()
        .unwrap();
    assert_eq!(r.termination, TerminationReason::IterationCap);
    assert_eq!(r.iterations, 20);
    assert!(!r.is_feasible());
    assert_eq!(r.best_eval.penalty, INVALID_PENALTY);
    assert!(!serde_json::to_string(&r).unwrap().contains("null"));
}

#[test]
fn a_given_initial_solution_is_where_the_search_starts() {
    let p = Quadratic::new(2, 101);
    let start = vec![3, 97];
    let r = run(
        &p,
        SolverConfig::stage2(),
        InitialSolution::Given(start.clone()),
        1,
    );
    let x0: Vec<f64> = start
        .iter()
        .zip(&p.vars)
        .map(|(&i, s)| s.value(i))
        .collect();
    let e0 = p.evaluate(&x0, &mut ());
    assert_eq!(r.history[0].best_cost, e0.cost);
    assert_eq!(r.best.indices, grid_optimum(&p));
    let bad = Executor::new(&p, GeneticSolver::new(SolverConfig::stage2()))
        .config(ExecutorConfig {
            n_max: 0,
            ..Default::default()
        })
        .run()
        .unwrap_err();
    assert!(
        bad.to_string()
            .contains("executor.n_max: must be at least 1"),
        "{bad}"
    );
}
