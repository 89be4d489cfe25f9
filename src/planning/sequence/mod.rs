//! The order of the tasks as a decision (`planner.order: "optimize"`): the order of least
//! cost under a model of the platform's moves between candidate stops and the arm's moves at
//! them ([`CostModel`]), keeping every `tasks[i].after`; exact up to [`EXACT_TASKS`] tasks
//! ([`best_order`]), by iterated local search beyond ([`improved_order`]). The two-stage
//! optimizer (or the benchmark planner) then plans the job in that order.

mod cost;
mod exact;
mod search;
#[cfg(test)]
mod tests;

pub use cost::{ALL_PAIRS_TASKS, CANDIDATES_PER_TASK, CostModel, NEAR_TASKS, NO_ROUTE_COST, Node};
pub use exact::{EXACT_TASKS, best_order};
pub use search::{KICKS, improved_order};

use super::reach::maps::ReachMaps;
use crate::job::{Job, TaskOrder};

/// The order (document indices) in which `job`'s tasks are served: the document's with
/// `planner.order` given, else the order of least [`CostModel::order_cost`] found that keeps
/// the precedence — the document's order where no other costs less. Stops the thesis'
/// variables cannot place come from the slices of `maps`.
pub fn execution_order(job: &Job, maps: &ReachMaps) -> Vec<usize> {
    let n = job.tasks().len();
    let given: Vec<usize> = (0..n).collect();
    if job.planner().order() == TaskOrder::Given || n < 2 {
        return given;
    }
    let model = CostModel::new(job, &job.collision_world(), maps);
    choose_order(&model, job.precedence(), job.planner().seed())
}

/// The order of least cost of `model` found that keeps `precedence`: exactly up to
/// [`EXACT_TASKS`] tasks; the given order `0, 1, ...` where it keeps the precedence and no
/// order found costs less.
pub fn choose_order(
    model: &CostModel,
    precedence: &crate::job::Precedence,
    seed: u64,
) -> Vec<usize> {
    let n = model.tasks();
    let given: Vec<usize> = (0..n).collect();
    let found = if n <= EXACT_TASKS {
        best_order(model, precedence)
    } else {
        improved_order(model, precedence, seed)
    };
    let keep_given =
        precedence.allows(&given) && model.order_cost(&given).0 <= model.order_cost(&found).0;
    if keep_given { given } else { found }
}
