//! The evaluations of earlier generations, by grid indices. A problem's evaluation is a
//! function of the candidate alone (what makes a run the same on any number of threads), so a
//! child that was evaluated before takes the stored evaluation: the search is the same, bit
//! for bit, with fewer evaluations. Near convergence the (4.19) step shrinks to a few grid
//! samples and most children are neighbours of the parents that were tried already.

use super::evaluation::Evaluation;
use super::population::Population;
use std::collections::HashMap;

/// Candidates kept at most; later ones are evaluated every time they occur (bounds memory on
/// long runs with many variables, ~100 bytes plus the indices per entry).
pub(crate) const MEMO_CAPACITY: usize = 1 << 16;

/// Evaluations by candidate (grid indices).
pub(crate) struct EvaluationMemo {
    map: HashMap<Box<[u32]>, Evaluation>,
}

impl EvaluationMemo {
    pub fn new() -> Self {
        Self {
            map: HashMap::new(),
        }
    }

    /// The stored evaluation of `indices`, if it was evaluated before.
    pub fn get(&self, indices: &[u32]) -> Option<&Evaluation> {
        self.map.get(indices)
    }

    /// Store the evaluations of the slots of `pop` that were evaluated in its generation.
    pub fn record(&mut self, pop: &Population) {
        for k in 0..pop.len {
            if !pop.evaluated[k] || self.map.len() >= MEMO_CAPACITY {
                continue;
            }
            let indices = pop.indices_of(k);
            if !self.map.contains_key(indices) {
                self.map.insert(indices.into(), pop.evals[k].clone());
            }
        }
    }

    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.map.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_evaluated_slots_are_recorded_and_the_first_evaluation_is_kept() {
        let mut pop = Population::new(2, 3);
        pop.indices.copy_from_slice(&[1, 2, 3, 4, 1, 2]);
        pop.evals = vec![
            Evaluation::feasible(1.0),
            Evaluation::feasible(2.0),
            Evaluation::feasible(3.0),
        ];
        pop.evaluated = vec![true, false, true];
        let mut memo = EvaluationMemo::new();
        memo.record(&pop);
        assert_eq!(memo.len(), 1);
        assert_eq!(memo.get(&[1, 2]), Some(&Evaluation::feasible(1.0)));
        assert_eq!(memo.get(&[3, 4]), None);
    }
}
