//! Property tests of the order search on random cost models and random precedence.

use super::*;
use crate::job::Precedence;
use proptest::prelude::*;

/// A random cost model: `n` tasks of 1 to 3 candidates, move and visit costs in [0, 10)
/// (not a metric), with or without an end; and a random precedence without cycle (edges
/// only from later to earlier tasks of a random permutation).
fn problem(n: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = (CostModel, Precedence)> {
    n.prop_flat_map(|n| {
        (
            proptest::collection::vec(proptest::collection::vec(0.0..10.0f64, 1..=3), n),
            any::<bool>(),
            Just((0..n).collect::<Vec<usize>>()).prop_shuffle(),
            proptest::collection::vec(proptest::bool::weighted(0.25), n * n),
            proptest::collection::vec(0.0..10.0f64, (2 + 3 * n) * (2 + 3 * n)),
        )
    })
    .prop_map(|(visits, has_end, perm, edges, pool)| {
        let n = visits.len();
        let nodes = 1 + visits.iter().map(Vec::len).sum::<usize>() + usize::from(has_end);
        let moves = pool[..nodes * nodes].to_vec();
        let position = |t: usize| perm.iter().position(|&p| p == t).unwrap();
        let after: Vec<Vec<usize>> = (0..n)
            .map(|i| {
                (0..n)
                    .filter(|&j| position(j) < position(i) && edges[i * n + j])
                    .collect()
            })
            .collect();
        (
            CostModel::from_costs(&visits, has_end, moves),
            Precedence::parse(&after).unwrap(),
        )
    })
}

/// The least cost of an order that keeps `precedence`, over every order.
fn brute_force(model: &CostModel, precedence: &Precedence) -> f64 {
    fn walk(model: &CostModel, p: &Precedence, order: &mut Vec<usize>, k: usize, best: &mut f64) {
        if k == order.len() {
            if p.allows(order) {
                *best = best.min(model.order_cost(order).0);
            }
            return;
        }
        for i in k..order.len() {
            order.swap(k, i);
            walk(model, p, order, k + 1, best);
            order.swap(k, i);
        }
    }
    let mut best = f64::INFINITY;
    walk(
        model,
        precedence,
        &mut (0..model.tasks()).collect(),
        0,
        &mut best,
    );
    best
}

proptest! {
    #[test]
    fn the_exact_order_costs_the_least_of_every_order_that_keeps_the_precedence(
        (model, precedence) in problem(1..=6)
    ) {
        let order = best_order(&model, &precedence);
        prop_assert!(precedence.allows(&order), "{order:?}");
        let best = brute_force(&model, &precedence);
        let cost = model.order_cost(&order).0;
        prop_assert!((cost - best).abs() <= 1e-9 * best.max(1.0), "{cost} against {best}");
        let chosen = choose_order(&model, &precedence, 7);
        prop_assert!((model.order_cost(&chosen).0 - best).abs() <= 1e-9 * best.max(1.0));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn the_local_search_keeps_the_precedence_and_never_costs_more_than_the_given_order(
        (model, precedence) in problem(13..=18), seed in any::<u64>()
    ) {
        let order = choose_order(&model, &precedence, seed);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        prop_assert_eq!(sorted, (0..model.tasks()).collect::<Vec<_>>());
        prop_assert!(precedence.allows(&order), "{:?}", order);
        let given: Vec<usize> = (0..model.tasks()).collect();
        if precedence.allows(&given) {
            prop_assert!(model.order_cost(&order).0 <= model.order_cost(&given).0);
        }
        prop_assert_eq!(order, choose_order(&model, &precedence, seed), "deterministic");
    }
}

proptest! {
    #[test]
    fn the_search_total_of_an_order_is_its_cost_bit_for_bit(
        (model, _) in problem(0..=9), shuffle in any::<u64>()
    ) {
        let n = model.tasks();
        let mut order: Vec<usize> = (0..n).collect();
        let mut rng = crate::optimize::seed_stream(shuffle, 0, 0, 0, 0);
        for k in (1..n).rev() {
            order.swap(k, crate::optimize::uniform_below(&mut rng, k as u64 + 1) as usize);
        }
        prop_assert_eq!(model.order_total(&order).to_bits(), model.order_cost(&order).0.to_bits());
    }
}
