//! Making and evaluating one generation in parallel. Child `k` of iteration `n` draws only
//! from its own stream `seed_stream(seed, stage, segment, n, k)` and reads only the previous
//! generation, so children can be built and evaluated on any thread in any order; results
//! land in slot `k`.

use super::crew::Crew;
use super::evaluation::Evaluation;
use super::generation::Operator;
use super::memo::EvaluationMemo;
use super::operators::{crossover, mutate, randomize};
use super::population::{GenerationView, Population};
use super::problem::{CombineTools, Problem, SegmentCombiner};
use super::rng::StreamKey;
use super::variables::{SearchBounds, fill_values};
use super::variation::{VariationContext, vary};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::{Mutex, PoisonError, TryLockError};

/// One scratch per rayon worker, created on first need and reused across iterations.
pub(crate) struct ScratchPool<S> {
    slots: Vec<Mutex<Option<S>>>,
}

impl<S: Send> ScratchPool<S> {
    pub fn new() -> Self {
        Self { slots: Vec::new() }
    }

    /// Make room for `threads` workers (the size of the pool the next generation runs in).
    pub fn ensure(&mut self, threads: usize) {
        while self.slots.len() < threads {
            self.slots.push(Mutex::new(None));
        }
    }

    /// Run `f` with the calling worker's scratch. Falls back to a fresh scratch when the
    /// caller is not a pool worker or its slot is busy (re-entrant use from a nested
    /// parallel evaluation), so it never blocks.
    pub fn with<P, R>(&self, problem: &P, f: impl FnOnce(&mut P::Scratch) -> R) -> R
    where
        P: Problem<Scratch = S>,
    {
        if let Some(slot) = rayon::current_thread_index().and_then(|i| self.slots.get(i)) {
            let guard = match slot.try_lock() {
                Ok(g) => Some(g),
                Err(TryLockError::Poisoned(p)) => Some(p.into_inner()),
                Err(TryLockError::WouldBlock) => None,
            };
            if let Some(mut g) = guard {
                let scratch = g.get_or_insert_with(|| problem.new_scratch());
                return f(scratch);
            }
        }
        f(&mut problem.new_scratch())
    }
}

/// Everything a child needs besides its own slot.
pub(crate) struct BreedContext<'a, P: Problem> {
    pub problem: &'a P,
    pub combiner: Option<&'a dyn SegmentCombiner>,
    pub ops: &'a [Operator],
    pub prev: GenerationView<'a>,
    pub bounds: &'a SearchBounds,
    pub variation: VariationContext,
    pub key: StreamKey,
    pub iteration: u64,
    pub scratch: &'a ScratchPool<P::Scratch>,
    /// The evaluations of earlier generations.
    pub memo: &'a EvaluationMemo,
}

/// Fill the first `ops.len()` slots of `cur` with the children of `ctx.prev`, evaluated —
/// by the run's [`Crew`] if it has one, else by rayon's work stealing. Elite copies, children
/// identical to a parent and children evaluated in an earlier generation
/// ([`EvaluationMemo`]) take that evaluation and are not evaluated again
/// (`evaluated[k] == false`).
pub(crate) fn breed_generation<P: Problem>(
    ctx: &BreedContext<'_, P>,
    cur: &mut Population,
    crew: Option<&Crew>,
) {
    let n = ctx.ops.len();
    let dim = cur.dim;
    cur.set_len(n);
    let Population {
        indices,
        x,
        evals,
        evaluated,
        ..
    } = cur;
    let (indices, x) = (&mut indices[..n * dim], &mut x[..n * dim]);
    let (evals, evaluated) = (&mut evals[..n], &mut evaluated[..n]);
    match crew {
        Some(crew) => {
            let slots: Vec<Mutex<ChildSlot<'_>>> = indices
                .chunks_mut(dim)
                .zip(x.chunks_mut(dim))
                .zip(evals.iter_mut())
                .zip(evaluated.iter_mut())
                .map(|(((indices, x), eval), evaluated)| {
                    Mutex::new(ChildSlot {
                        indices,
                        x,
                        eval,
                        evaluated,
                    })
                })
                .collect();
            let work = |k: usize| {
                let mut slot = slots[k].lock().unwrap_or_else(PoisonError::into_inner);
                breed_child(ctx, k, &mut slot);
            };
            crew.for_each(n, &work);
        }
        None => indices
            .par_chunks_mut(dim)
            .zip(x.par_chunks_mut(dim))
            .zip(evals.par_iter_mut())
            .zip(evaluated.par_iter_mut())
            .enumerate()
            .for_each(|(k, (((indices, x), eval), evaluated))| {
                let mut slot = ChildSlot {
                    indices,
                    x,
                    eval,
                    evaluated,
                };
                breed_child(ctx, k, &mut slot);
            }),
    }
}

/// Slot `k` of the generation being bred.
struct ChildSlot<'a> {
    indices: &'a mut [u32],
    x: &'a mut [f64],
    eval: &'a mut Evaluation,
    evaluated: &'a mut bool,
}

/// Make child `k` and evaluate it, unless its evaluation is known.
fn breed_child<P: Problem>(ctx: &BreedContext<'_, P>, k: usize, slot: &mut ChildSlot<'_>) {
    let ChildSlot {
        indices: child,
        x: xs,
        eval,
        evaluated: done,
    } = slot;
    **done = false;
    if let Operator::Elite { rank } = ctx.ops[k] {
        let parent = ctx.prev.parent(rank);
        child.copy_from_slice(parent.indices);
        xs.copy_from_slice(parent.x);
        eval.clone_from(parent.eval);
        return;
    }
    let mut rng = ctx.key.stream(ctx.iteration, k as u32);
    make_child(ctx, k, &mut rng, child);
    if let Some(p) = (0..ctx.prev.parent_count())
        .map(|r| ctx.prev.parent(r))
        .find(|p| p.indices == &**child)
    {
        xs.copy_from_slice(p.x);
        eval.clone_from(p.eval);
        return;
    }
    fill_values(ctx.problem.variables(), child, xs);
    if let Some(seen) = ctx.memo.get(child) {
        eval.clone_from(seen);
        return;
    }
    **done = true;
    **eval = ctx
        .scratch
        .with(ctx.problem, |s| ctx.problem.evaluate(xs, s))
        .sanitized();
}

/// Evaluate one candidate on the calling thread (the initial solution).
pub(crate) fn evaluate_one<P: Problem>(
    problem: &P,
    scratch: &ScratchPool<P::Scratch>,
    x: &[f64],
) -> Evaluation {
    scratch
        .with(problem, |s| problem.evaluate(x, s))
        .sanitized()
}

pub(crate) fn make_child<P: Problem>(
    ctx: &BreedContext<'_, P>,
    k: usize,
    rng: &mut ChaCha8Rng,
    child: &mut [u32],
) {
    let prev = &ctx.prev;
    let (bounds, var) = (ctx.bounds, &ctx.variation);
    match ctx.ops[k] {
        Operator::Elite { rank } => child.copy_from_slice(prev.parent(rank).indices),
        Operator::Variation { rank } => {
            child.copy_from_slice(prev.parent(rank).indices);
            vary(rng, bounds, var, child);
        }
        Operator::Crossover { first, second } => {
            crossover(
                rng,
                prev.parent(first).indices,
                prev.parent(second).indices,
                child,
            );
        }
        Operator::CrossoverVariation { first, second } => {
            crossover(
                rng,
                prev.parent(first).indices,
                prev.parent(second).indices,
                child,
            );
            vary(rng, bounds, var, child);
        }
        Operator::Mutation { rank, probability } => {
            child.copy_from_slice(prev.parent(rank).indices);
            mutate(rng, bounds, probability, child);
        }
        Operator::Random => randomize(rng, bounds, child),
        Operator::Combine(recipe) => {
            child.copy_from_slice(prev.parent(0).indices);
            let combined = ctx.combiner.is_some_and(|c| {
                let mut tools = CombineTools {
                    rng: &mut *rng,
                    bounds,
                    variation: *var,
                };
                c.combine(recipe, prev, &mut tools, child)
            });
            if !combined {
                // Fallback: crossover of the best with another parent, then variation.
                let parents = prev.parent_count();
                let partner = if parents > 1 {
                    1 + k % (parents - 1)
                } else {
                    0
                };
                crossover(
                    rng,
                    prev.parent(0).indices,
                    prev.parent(partner).indices,
                    child,
                );
                vary(rng, bounds, var, child);
            }
        }
    }
    bounds.clamp(child);
}
