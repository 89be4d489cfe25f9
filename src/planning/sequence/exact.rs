//! The order of least cost, exactly: dynamic programming over the sets of served tasks
//! (Held–Karp) with the candidate stop of the last served task as part of the state, a task
//! entering a set only once every task it must follow is in it. O(2ⁿ · c² · n) for n tasks
//! of c candidates each.

use super::cost::CostModel;
use crate::job::Precedence;

/// Most tasks [`best_order`] is used for (2¹² sets of up to 36 candidate stops).
pub const EXACT_TASKS: usize = 12;

/// The order of the tasks of `model` of least [`CostModel::order_cost`] that keeps
/// `precedence`; ties go to the order whose sets and stops are enumerated first.
///
/// # Panics
/// With more than 20 tasks (the table would not fit) or a precedence with a cycle.
pub fn best_order(model: &CostModel, precedence: &Precedence) -> Vec<usize> {
    let n = model.tasks();
    assert!(n <= 20, "{n} tasks are too many for the exact order");
    if n == 0 {
        return Vec::new();
    }
    let required: Vec<u32> = (0..n)
        .map(|i| precedence.after(i).iter().fold(0u32, |m, &j| m | 1 << j))
        .collect();
    // Candidate slots 0..count: node `first + slot`, of task `task_of[slot]`.
    let first = model.candidates(0).start;
    let count = model.candidates(n - 1).end - first;
    let task_of: Vec<usize> = (0..count)
        .map(|s| {
            (0..n)
                .find(|&i| model.candidates(i).contains(&(first + s)))
                .expect("every slot belongs to a task")
        })
        .collect();
    let sets = 1usize << n;
    let mut cost = vec![f64::INFINITY; sets * count];
    let mut parent = vec![usize::MAX; sets * count];
    for (s, &i) in task_of.iter().enumerate() {
        if required[i] == 0 {
            let v = first + s;
            cost[(1 << i) * count + s] = model.move_cost(model.start(), v) + model.node(v).visit;
        }
    }
    for set in 1..sets {
        for s in 0..count {
            let here = cost[set * count + s];
            if !here.is_finite() || set & (1 << task_of[s]) == 0 {
                continue;
            }
            let u = first + s;
            for (j, &before) in required.iter().enumerate() {
                if set & (1 << j) != 0 || before & !(set as u32) != 0 {
                    continue;
                }
                let next = set | 1 << j;
                for v in model.candidates(j) {
                    let t = v - first;
                    let c = here + model.move_cost(u, v) + model.node(v).visit;
                    if c < cost[next * count + t] {
                        cost[next * count + t] = c;
                        parent[next * count + t] = s;
                    }
                }
            }
        }
    }
    let full = sets - 1;
    let mut last = (0..count)
        .map(|s| (s, cost[full * count + s] + model.finish_cost(first + s)))
        .fold((usize::MAX, f64::INFINITY), |best, (s, c)| {
            if c < best.1 { (s, c) } else { best }
        })
        .0;
    assert!(
        last != usize::MAX,
        "a precedence without cycle leaves an order"
    );
    let mut order = Vec::with_capacity(n);
    let mut set = full;
    while last != usize::MAX {
        order.push(task_of[last]);
        let before = parent[set * count + last];
        set &= !(1 << task_of[last]);
        last = before;
    }
    order.reverse();
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tasks on a line at x = 1, 2, ..., each with one candidate, the start at 0; a move
    /// costs its distance.
    fn line(xs: &[f64], end: Option<f64>) -> CostModel {
        let mut places = vec![0.0];
        places.extend(xs);
        places.extend(end);
        let moves = places
            .iter()
            .flat_map(|a| places.iter().map(move |b| (a - b).abs()))
            .collect();
        let visits: Vec<Vec<f64>> = xs.iter().map(|_| vec![1.0]).collect();
        CostModel::from_costs(&visits, end.is_some(), moves)
    }

    #[test]
    fn tasks_on_a_line_are_served_outwards_and_back_to_the_end() {
        let model = line(&[3.0, 1.0, 2.0], None);
        assert_eq!(best_order(&model, &Precedence::none(3)), [1, 2, 0]);
        // An end beyond the farthest task: the same; an end back at the start: the same
        // sweep, now the cost of coming back is paid too.
        let back = line(&[3.0, 1.0, 2.0], Some(0.0));
        let order = best_order(&back, &Precedence::none(3));
        assert_eq!(back.order_cost(&order).0, 3.0 + 6.0);
    }

    #[test]
    fn precedence_is_kept_even_where_it_costs() {
        let model = line(&[3.0, 1.0, 2.0], None);
        // Task 1 (x = 1) only after task 0 (x = 3).
        let p = Precedence::parse(&[vec![], vec![0], vec![]]).unwrap();
        let order = best_order(&model, &p);
        assert!(p.allows(&order), "{order:?}");
        assert_eq!(model.order_cost(&order).0, 3.0 + 2.0 + 1.0 + 2.0);
    }
}
