//! Precedence between the tasks of a job: `tasks[i].after = [j, ...]` — task i is served only
//! after every task j. Validated once into [`Precedence`]: every index names another task of
//! the job, and the relation has no cycle (a cycle leaves no order that serves every task).

use crate::validation::{ValidationErrors, Validator};

/// The validated precedence relation: per task, the tasks it must follow (sorted, each once).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Precedence {
    after: Vec<Vec<usize>>,
}

impl Precedence {
    /// No precedence between the `n` tasks of a job.
    pub fn none(n: usize) -> Self {
        Precedence {
            after: vec![Vec::new(); n],
        }
    }

    /// Validate `after[i]` (the document's `tasks[i].after`) for a job of `after.len()`
    /// tasks. Field paths are `tasks[i].after[k]` for an index, `tasks[i].after` for a cycle
    /// through task i; a cycle is reported once, at its lowest task, naming every task on it.
    pub fn parse(after: &[Vec<usize>]) -> Result<Precedence, ValidationErrors> {
        let n = after.len();
        let mut v = Validator::new();
        let mut lists = Vec::with_capacity(n);
        for (i, list) in after.iter().enumerate() {
            let mut kept = Vec::with_capacity(list.len());
            for (k, &j) in list.iter().enumerate() {
                let field = format!("tasks[{i}].after[{k}]");
                if !v.check(
                    j < n,
                    field.clone(),
                    format!("must be the index of a task of the job, below {n} (is {j})"),
                ) {
                    continue;
                }
                if v.check(j != i, field, "must not name the task itself") {
                    kept.push(j);
                }
            }
            kept.sort_unstable();
            kept.dedup();
            lists.push(kept);
        }
        let precedence = Precedence { after: lists };
        if v.is_ok()
            && let Some(cycle) = precedence.cycle()
        {
            let names: Vec<String> = cycle
                .iter()
                .chain(cycle.first())
                .map(|t| format!("tasks[{t}]"))
                .collect();
            v.fail(
                format!("tasks[{}].after", cycle[0]),
                format!(
                    "precedence cycle: {} — no order serves each of these tasks after the \
                     next; remove one of these `after` entries",
                    names.join(" after ")
                ),
            );
        }
        v.finish(precedence)
    }

    /// Number of tasks.
    pub fn len(&self) -> usize {
        self.after.len()
    }

    /// Whether the job has no tasks.
    pub fn is_empty(&self) -> bool {
        self.after.is_empty()
    }

    /// Whether no task has to follow another.
    pub fn is_unconstrained(&self) -> bool {
        self.after.iter().all(Vec::is_empty)
    }

    /// The tasks task `i` must follow, ascending.
    pub fn after(&self, i: usize) -> &[usize] {
        &self.after[i]
    }

    /// The first pair `(i, j)` of `order` (task indices in execution order) in which task
    /// i comes before a task j it must follow; `None` when `order` keeps the relation.
    pub fn first_violation(&self, order: &[usize]) -> Option<(usize, usize)> {
        let mut position = vec![usize::MAX; self.after.len()];
        for (k, &i) in order.iter().enumerate() {
            position[i] = k;
        }
        order.iter().find_map(|&i| {
            self.after[i]
                .iter()
                .find(|&&j| position[j] > position[i])
                .map(|&j| (i, j))
        })
    }

    /// Whether `order` (a permutation of the tasks) serves every task after the tasks it
    /// must follow.
    pub fn allows(&self, order: &[usize]) -> bool {
        self.after.iter().all(Vec::is_empty) || self.first_violation(order).is_none()
    }

    /// A cycle of the relation, `[t0, t1, ...]` with each task after the next and the last
    /// after `t0`, starting at its lowest task; the one found first by a depth-first search
    /// from the lowest task.
    fn cycle(&self) -> Option<Vec<usize>> {
        // 0: unvisited, 1: on the current path, 2: done.
        let n = self.after.len();
        let mut state = vec![0u8; n];
        let mut path: Vec<(usize, usize)> = Vec::new();
        for root in 0..n {
            if state[root] != 0 {
                continue;
            }
            state[root] = 1;
            path.push((root, 0));
            while let Some(&mut (i, ref mut next)) = path.last_mut() {
                let Some(&j) = self.after[i].get(*next) else {
                    state[i] = 2;
                    path.pop();
                    continue;
                };
                *next += 1;
                match state[j] {
                    0 => {
                        state[j] = 1;
                        path.push((j, 0));
                    }
                    1 => {
                        let from = path.iter().position(|&(t, _)| t == j).expect("on path");
                        let mut cycle: Vec<usize> = path[from..].iter().map(|&(t, _)| t).collect();
                        let lowest = (0..cycle.len()).min_by_key(|&k| cycle[k]).expect("cycle");
                        cycle.rotate_left(lowest);
                        return Some(cycle);
                    }
                    _ => {}
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(after: &[Vec<usize>]) -> Vec<String> {
        match Precedence::parse(after) {
            Ok(_) => vec![],
            Err(e) => e.0.iter().map(|e| e.to_string()).collect(),
        }
    }

    #[test]
    fn an_index_outside_the_job_or_of_the_task_itself_is_refused_by_its_path() {
        assert_eq!(
            errors(&[vec![], vec![0, 3], vec![2]]),
            [
                "tasks[1].after[1]: must be the index of a task of the job, below 3 (is 3)",
                "tasks[2].after[0]: must not name the task itself",
            ]
        );
    }

    #[test]
    fn a_cycle_is_refused_naming_every_task_on_it() {
        // 1 after 2, 2 after 3, 3 after 1; task 0 after 1 hangs off the cycle.
        let e = errors(&[vec![1], vec![2], vec![3], vec![1]]);
        assert_eq!(
            e,
            [
                "tasks[1].after: precedence cycle: tasks[1] after tasks[2] after tasks[3] after \
              tasks[1] — no order serves each of these tasks after the next; remove one of \
              these `after` entries"
            ]
        );
        assert_eq!(errors(&[vec![1], vec![0]]).len(), 1);
    }

    #[test]
    fn a_relation_without_cycle_is_kept_sorted_and_without_repeats() {
        let p = Precedence::parse(&[vec![], vec![0], vec![1, 0, 1]]).unwrap();
        assert_eq!(p.after(2), [0, 1]);
        assert!(!p.is_unconstrained());
        assert!(p.allows(&[0, 1, 2]));
        assert_eq!(p.first_violation(&[0, 2, 1]), Some((2, 1)));
        assert_eq!(p.first_violation(&[2, 1, 0]), Some((2, 0)));
        assert!(Precedence::none(3).allows(&[2, 1, 0]));
    }
}
