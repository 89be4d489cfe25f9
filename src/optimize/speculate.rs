//! Evaluating the next generation's likely children while a crew member would idle.
//!
//! A generation ends when its last child is evaluated; the thread that runs out of children
//! first waits for it (and a member then also for the caller to rank the generation and
//! breed the next). Instead it guesses the next generation from the children finished so
//! far — the same narrowing, ranking and variation rule the solver applies to the whole
//! generation, with the children still being evaluated left out — breeds some of its
//! children from their own random streams, and the crew evaluates them while it would wait
//! (the caller only while the generation's last child is being evaluated). When the next
//! generation breeds a child with exactly these grid indices, the child takes the stored
//! evaluation and counts it as evaluated. An evaluation is a function of the candidate alone
//! ([`Problem`]), so this is the evaluation the child would have computed, bit for bit,
//! whether or not the guess was right; a wrong guess costs the time a thread would have
//! idled (on the caller, at most the rest of one evaluation besides). Children are guessed
//! last slot first, since the crew claims the next generation's slots in order.

use super::breed::{BreedContext, make_child};
use super::evaluation::Evaluation;
use super::generation::Operator;
use super::population::Population;
use super::problem::Problem;
use super::variables::{SearchBounds, fill_values};
use super::variation::VariationContext;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Children guessed per generation at most: an idle member evaluates one or two before the
/// next generation starts, and stops at the first that runs into it.
const GUESSES: usize = 4;

/// A guessed child of generation `iteration`.
struct Guess {
    iteration: u64,
    indices: Vec<u32>,
    x: Vec<f64>,
}

/// A guessed child of generation `iteration`, evaluated.
struct Guessed {
    iteration: u64,
    indices: Vec<u32>,
    eval: Evaluation,
}

/// The finished part of the generation being evaluated, and the bounds it leaves.
struct Provisional {
    pop: Population,
    bounds: SearchBounds,
    child: Vec<u32>,
}

/// What the solver knows beyond the generation: the best so far and the parents kept.
pub(crate) struct Lookahead<'a, P: Problem> {
    pub speculation: &'a Speculation<P>,
    pub best: &'a Evaluation,
    pub keep: usize,
}

/// Counts of one run, for the run's log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct SpeculationCounts {
    pub guessed: u64,
    pub evaluated: u64,
    pub taken: u64,
}

/// See the module documentation. One per run; shared by the crew.
pub(crate) struct Speculation<P: Problem> {
    /// The generation being bred; guesses for earlier ones are stale.
    current: AtomicU64,
    queue: Mutex<Vec<Guess>>,
    done: Mutex<Vec<Guessed>>,
    scratch: Mutex<Vec<P::Scratch>>,
    provisional: Mutex<Option<Provisional>>,
    guessed: AtomicU64,
    evaluated: AtomicU64,
    taken: AtomicU64,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl<P: Problem> Speculation<P> {
    pub fn new() -> Self {
        Self {
            current: AtomicU64::new(0),
            queue: Mutex::new(Vec::new()),
            done: Mutex::new(Vec::new()),
            scratch: Mutex::new(Vec::new()),
            provisional: Mutex::new(None),
            guessed: AtomicU64::new(0),
            evaluated: AtomicU64::new(0),
            taken: AtomicU64::new(0),
        }
    }

    /// Generation `iteration` is being bred: nothing more is evaluated for it, and what was
    /// evaluated for earlier ones is dropped.
    pub fn begin(&self, iteration: u64) {
        self.current.store(iteration, Ordering::Release);
        lock(&self.queue).clear();
        lock(&self.done).retain(|g| g.iteration >= iteration);
    }

    /// The stored evaluation of child `indices` of generation `iteration`, if it was guessed
    /// and evaluated (it is handed out once).
    pub fn take(&self, iteration: u64, indices: &[u32]) -> Option<Evaluation> {
        let mut done = lock(&self.done);
        let at = done
            .iter()
            .position(|g| g.iteration == iteration && g.indices == indices)?;
        self.taken.fetch_add(1, Ordering::Relaxed);
        Some(done.swap_remove(at).eval)
    }

    /// Evaluate one guessed child of the next generation; false if none is waiting.
    pub fn run_one(&self, problem: &P) -> bool {
        let guess = {
            let mut queue = lock(&self.queue);
            let current = self.current.load(Ordering::Acquire);
            queue.retain(|g| g.iteration >= current);
            if queue.is_empty() {
                return false;
            }
            queue.remove(0)
        };
        let mut scratch = lock(&self.scratch)
            .pop()
            .unwrap_or_else(|| problem.new_scratch());
        let eval = problem.evaluate(&guess.x, &mut scratch).sanitized();
        lock(&self.scratch).push(scratch);
        self.evaluated.fetch_add(1, Ordering::Relaxed);
        // Its generation may have begun meanwhile; the evaluation is still of use to the
        // children not yet bred.
        if guess.iteration >= self.current.load(Ordering::Acquire) {
            lock(&self.done).push(Guessed {
                iteration: guess.iteration,
                indices: guess.indices,
                eval,
            });
        }
        true
    }

    /// Guess children of generation `ctx.iteration + 1` from the finished children of
    /// `ctx.iteration`, which `fill` copies into the population it is given (in slot order,
    /// setting its `len`), and queue them for [`Self::run_one`].
    pub fn guess(
        &self,
        ctx: &BreedContext<'_, P>,
        look: &Lookahead<'_, P>,
        fill: impl FnOnce(&mut Population),
    ) {
        let problem = ctx.problem;
        let dim = problem.variables().len();
        let mut slot = lock(&self.provisional);
        let Provisional { pop, bounds, child } = slot.get_or_insert_with(|| Provisional {
            pop: Population::new(dim, ctx.ops.len()),
            bounds: ctx.bounds.clone(),
            child: vec![0; dim],
        });
        fill(pop);
        if pop.len == 0 {
            return;
        }
        // The solver's end of a generation, on its finished part.
        bounds.clone_from(ctx.bounds);
        for k in 0..pop.len {
            if pop.evaluated[k] {
                problem.restrict_search(pop.indices_of(k), pop.x_of(k), &pop.evals[k], bounds);
            }
        }
        pop.rank(look.keep, problem.segments());
        let top = &pop.evals[pop.order[0]];
        let improved = top.is_better_than(look.best);
        let best = if improved { top } else { look.best };
        let next = BreedContext {
            problem,
            combiner: ctx.combiner,
            ops: ctx.ops,
            prev: pop.view(),
            bounds,
            variation: VariationContext {
                unchanged: if improved {
                    0
                } else {
                    ctx.variation.unchanged.saturating_add(1)
                },
                penalized: !best.is_feasible(),
                ..ctx.variation
            },
            key: ctx.key,
            iteration: ctx.iteration + 1,
            scratch: ctx.scratch,
            memo: ctx.memo,
            lookahead: None,
        };
        let mut guesses = Vec::new();
        for k in (0..ctx.ops.len()).rev() {
            if guesses.len() == GUESSES {
                break;
            }
            if matches!(ctx.ops[k], Operator::Elite { .. }) {
                continue;
            }
            let mut rng = next.key.stream(next.iteration, k as u32);
            make_child(&next, k, &mut rng, child);
            let child = &child[..];
            // Children the next generation takes from a parent or the memo are not evaluated.
            let parents = (0..next.prev.parent_count()).map(|r| next.prev.parent(r).indices);
            let known = (0..pop.len).any(|s| pop.evaluated[s] && pop.indices_of(s) == child)
                || ctx.memo.get(child).is_some();
            if parents.into_iter().any(|p| p == child)
                || known
                || guesses.iter().any(|g: &Guess| g.indices == child)
            {
                continue;
            }
            let mut x = vec![0.0; dim];
            fill_values(problem.variables(), child, &mut x);
            guesses.push(Guess {
                iteration: next.iteration,
                indices: child.to_vec(),
                x,
            });
        }
        self.guessed
            .fetch_add(guesses.len() as u64, Ordering::Relaxed);
        *lock(&self.queue) = guesses;
    }

    pub fn counts(&self) -> SpeculationCounts {
        SpeculationCounts {
            guessed: self.guessed.load(Ordering::Relaxed),
            evaluated: self.evaluated.load(Ordering::Relaxed),
            taken: self.taken.load(Ordering::Relaxed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::config::{InitialSolution, SolverConfig};
    use crate::optimize::crew::Crew;
    use crate::optimize::rng::StreamKey;
    use crate::optimize::solver::{GeneticSolver, IterationReport};
    use crate::optimize::variables::VariableSpec;
    use std::time::{Duration, Instant};

    /// A bowl in six variables whose evaluation takes about 100 µs, so that a member of a
    /// two-thread crew regularly waits for the last child of a generation.
    struct SlowBowl {
        vars: Vec<VariableSpec>,
    }

    impl Problem for SlowBowl {
        type Scratch = ();
        fn variables(&self) -> &[VariableSpec] {
            &self.vars
        }
        fn new_scratch(&self) {}
        fn evaluate(&self, x: &[f64], _: &mut ()) -> Evaluation {
            let until = Instant::now() + Duration::from_micros(100);
            while Instant::now() < until {
                std::hint::spin_loop();
            }
            let cost = x
                .iter()
                .enumerate()
                .map(|(i, v)| (v - 0.1 * i as f64).powi(2));
            Evaluation::feasible(cost.sum())
        }
    }

    /// 60 generations of the stage-1 recipe on `threads` threads with a crew that guesses:
    /// the reports, the last generation's candidates, and what was guessed.
    fn run(threads: usize) -> (Vec<IterationReport>, Vec<u32>, SpeculationCounts) {
        let problem = SlowBowl {
            vars: vec![VariableSpec::new(-1.0, 1.0, 201); 6],
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let speculation = Speculation::new();
            let idle = || speculation.run_one(&problem);
            let mut solver = GeneticSolver::new(SolverConfig::stage1());
            let key = StreamKey::new(7, 1, 0);
            let mut reports = vec![
                solver
                    .init(&problem, &InitialSolution::Random, key, 50)
                    .unwrap(),
            ];
            Crew::with(Some(&idle), |crew| {
                for _ in 0..60 {
                    let r = solver.next_iter_on(&problem, Some(crew), Some(&speculation));
                    reports.push(r.unwrap());
                }
            });
            let generation = solver.generation().unwrap();
            let last = generation
                .iter_ranked()
                .flat_map(|m| m.indices.to_vec())
                .collect();
            (reports, last, speculation.counts())
        })
    }

    #[test]
    fn children_evaluated_ahead_by_an_idle_member_leave_every_generation_the_same_bit_for_bit() {
        let (reference, last, counts) = run(1);
        assert_eq!(
            counts,
            SpeculationCounts::default(),
            "one thread has no members"
        );
        // On a loaded machine a member may not be idle at the right moments in one run.
        let mut taken = 0;
        for _ in 0..5 {
            let (reports, last2, counts) = run(2);
            assert_eq!(reports, reference);
            assert_eq!(last2, last);
            let bits =
                |r: &[IterationReport]| r.iter().map(|r| r.best_cost.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&reports), bits(&reference));
            assert!(
                counts.taken <= counts.evaluated && counts.evaluated <= counts.guessed,
                "{counts:?}"
            );
            taken = counts.taken;
            if taken > 0 {
                break;
            }
        }
        assert!(taken > 0, "no guess was taken in five runs");
    }
}
