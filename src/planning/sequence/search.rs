//! A good order for more tasks than the exact search takes: iterated local search. From the
//! better of the given order (where it keeps the precedence) and a greedy nearest-next
//! order, Or-opt (a run of one to three tasks moved elsewhere) and 2-opt (a run reversed)
//! moves are applied while one lowers [`CostModel::order_cost`] and keeps the precedence;
//! then [`KICKS`] times a double-bridge kick (three cuts, the middle runs swapped) drawn from
//! the job's seed starts another descent, kept where it ends lower. Deterministic for the
//! seed; the number of moves tried, not the time, bounds it.

use super::cost::CostModel;
use crate::job::Precedence;
use crate::optimize::{seed_stream, uniform_below};

/// Kicks of the iterated local search.
pub const KICKS: usize = 24;
/// Longest run an Or-opt move carries.
const OR_OPT_RUN: usize = 3;
/// Stream of the job's seed the kicks are drawn from (stages 1 and 2 are the optimizer's).
const STREAM_STAGE: u32 = 3;

/// A low-cost order of the tasks of `model` that keeps `precedence`, starting from `given`
/// (the document's order) where that keeps it.
pub fn improved_order(model: &CostModel, precedence: &Precedence, seed: u64) -> Vec<usize> {
    let n = model.tasks();
    let given: Vec<usize> = (0..n).collect();
    let greedy = greedy_order(model, precedence);
    let mut best = descend(model, precedence, greedy);
    if precedence.allows(&given) {
        let from_given = descend(model, precedence, given);
        if from_given.1 < best.1 {
            best = from_given;
        }
    }
    if n < 8 {
        return best.0;
    }
    let mut rng = seed_stream(seed, STREAM_STAGE, 0, 0, 0);
    for _ in 0..KICKS {
        let mut cuts = [0usize; 3];
        for c in &mut cuts {
            *c = 1 + uniform_below(&mut rng, (n - 1) as u64) as usize;
        }
        cuts.sort_unstable();
        let [a, b, c] = cuts;
        if a == b || b == c {
            continue;
        }
        let o = &best.0;
        let kicked: Vec<usize> = o[..a]
            .iter()
            .chain(&o[b..c])
            .chain(&o[a..b])
            .chain(&o[c..])
            .copied()
            .collect();
        if !precedence.allows(&kicked) {
            continue;
        }
        let tried = descend(model, precedence, kicked);
        if tried.1 < best.1 {
            best = tried;
        }
    }
    best.0
}

/// From the start, each time the task (of those whose predecessors are served) whose best
/// candidate is cheapest to move to and serve from the current stop.
fn greedy_order(model: &CostModel, precedence: &Precedence) -> Vec<usize> {
    let n = model.tasks();
    let mut served = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut here = model.start();
    for _ in 0..n {
        let (mut pick, mut best) = ((usize::MAX, usize::MAX), f64::INFINITY);
        for i in 0..n {
            if served[i] || precedence.after(i).iter().any(|&j| !served[j]) {
                continue;
            }
            for v in model.candidates(i) {
                let c = model.move_cost(here, v) + model.node(v).visit;
                if c < best {
                    (pick, best) = ((i, v), c);
                }
            }
        }
        served[pick.0] = true;
        order.push(pick.0);
        here = pick.1;
    }
    order
}

/// Or-opt and 2-opt moves, the first that lowers the cost taken each time, until none does.
fn descend(model: &CostModel, precedence: &Precedence, order: Vec<usize>) -> (Vec<usize>, f64) {
    let n = order.len();
    let mut cost = model.order_total(&order);
    let mut order = order;
    let mut trial = Vec::with_capacity(n);
    let mut improved = true;
    while improved {
        improved = false;
        // Or-opt: the run order[i..i + len] moved to before position j of the rest.
        'or_opt: for len in 1..=OR_OPT_RUN.min(n.saturating_sub(1)) {
            for i in 0..=n - len {
                for j in 0..=n - len {
                    if j == i {
                        continue;
                    }
                    trial.clear();
                    let rest = order[..i].iter().chain(&order[i + len..]);
                    let run = &order[i..i + len];
                    for (k, &t) in rest.enumerate() {
                        if k == j {
                            trial.extend_from_slice(run);
                        }
                        trial.push(t);
                    }
                    if j == n - len {
                        trial.extend_from_slice(run);
                    }
                    if let Some(c) = better(model, precedence, &trial, cost) {
                        (order, cost) = (trial.clone(), c);
                        improved = true;
                        break 'or_opt;
                    }
                }
            }
        }
        if improved {
            continue;
        }
        // 2-opt: order[i..=j] reversed.
        'two_opt: for i in 0..n {
            for j in i + 1..n {
                trial.clear();
                trial.extend_from_slice(&order);
                trial[i..=j].reverse();
                if let Some(c) = better(model, precedence, &trial, cost) {
                    (order, cost) = (trial.clone(), c);
                    improved = true;
                    break 'two_opt;
                }
            }
        }
    }
    (order, cost)
}

/// The cost of `trial` when it keeps `precedence` and costs less than `than` (by more than
/// rounding).
fn better(model: &CostModel, precedence: &Precedence, trial: &[usize], than: f64) -> Option<f64> {
    if !precedence.allows(trial) {
        return None;
    }
    let c = model.order_total(trial);
    (c < than - 1e-9 * than.abs()).then_some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tasks at points of the plane, one candidate each, the start at the origin; a move
    /// costs its distance.
    fn plane(points: &[(f64, f64)]) -> CostModel {
        let mut places = vec![(0.0, 0.0)];
        places.extend(points);
        let moves = places
            .iter()
            .flat_map(|a| places.iter().map(move |b| (a.0 - b.0).hypot(a.1 - b.1)))
            .collect();
        let visits: Vec<Vec<f64>> = points.iter().map(|_| vec![0.0]).collect();
        CostModel::from_costs(&visits, false, moves)
    }

    #[test]
    fn tasks_around_a_circle_are_served_around_it() {
        // 20 points on a circle through the start, given in a scrambled order.
        let n = 20;
        let points: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * ((k * 7) % n) as f64 / n as f64;
                (a.cos() - 1.0, a.sin())
            })
            .collect();
        let model = plane(&points);
        let order = improved_order(&model, &Precedence::none(n), 0);
        let cost = model.order_cost(&order).0;
        // Around the circle from the start: the polygon less one edge.
        let edge = 2.0 * (std::f64::consts::PI / n as f64).sin();
        assert!(cost <= (n - 1) as f64 * edge + 1e-9, "{cost} for {order:?}");
        assert_eq!(order, improved_order(&model, &Precedence::none(n), 0));
    }
}
