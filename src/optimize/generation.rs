//! The generation recipe as data: how many children each operator produces per iteration and
//! how many of the best are kept as parents. The presets are the lists of Appendix B.

use super::problem::CombineRecipe;
use crate::validation::{ValidationErrors, Validator};
use serde::{Deserialize, Serialize};

/// How one child of a generation is produced. `rank` refers to the parents — the best
/// distinct candidates of the previous generation, best first (0 = best); a rank beyond the
/// available parents means the last (worst kept) parent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Operator {
    /// The parent unaltered, with its evaluation carried over (not re-evaluated).
    Elite { rank: usize },
    /// Small random variation of the parent with the (4.19) step.
    Variation { rank: usize },
    /// Uniform crossover of two parents.
    Crossover { first: usize, second: usize },
    /// Uniform crossover of two parents, then a small variation.
    CrossoverVariation { first: usize, second: usize },
    /// Each variable of the parent randomized with `probability` (at least one).
    Mutation { rank: usize, probability: f64 },
    /// Every variable drawn uniformly from its range.
    Random,
    /// Problem-specific combination ([`crate::optimize::SegmentCombiner`]); without a combiner
    /// (or when it declines), crossover of the best with another parent plus variation.
    Combine(CombineRecipe),
}

/// `count` children made by `operator`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanEntry {
    pub operator: Operator,
    pub count: usize,
}

/// The recipe of one generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenerationPlan {
    /// Number of best distinct candidates kept as parents of the next generation.
    pub keep: usize,
    pub entries: Vec<PlanEntry>,
}

/// Mutation probability of the stage-2 preset (the thesis gives none).
pub const STAGE2_MUTATION_PROBABILITY: f64 = 0.5;

fn entry(operator: Operator, count: usize) -> PlanEntry {
    PlanEntry { operator, count }
}

impl GenerationPlan {
    /// First algorithm (Appendix B): 15 children per iteration, the 4 best kept —
    /// 1 copy of the best, 4 small variations of the best, 2 of the second best, and 8
    /// problem-specific combinations.
    pub fn stage1() -> Self {
        use CombineRecipe::*;
        use Operator::*;
        Self {
            keep: 4,
            entries: vec![
                entry(Elite { rank: 0 }, 1),
                entry(Variation { rank: 0 }, 4),
                entry(Variation { rank: 1 }, 2),
                entry(Combine(StraightLinePaths), 1),
                entry(
                    Combine(BestConfigsWithBestSegmentPaths { vary_paths: false }),
                    1,
                ),
                entry(
                    Combine(BestConfigsWithBestSegmentPaths { vary_paths: true }),
                    1,
                ),
                entry(Combine(BestPerSegment { vary_paths: false }), 1),
                entry(Combine(BestPerSegment { vary_paths: true }), 2),
                entry(Combine(BestConfigPerSegmentRandomPaths), 2),
            ],
        }
    }

    /// Second algorithm (4.4.5, Appendix B): 7 children per iteration, the 4 best kept — the
    /// best, 2 variations of the best, 2 of the second best and 2 mutations of the best.
    pub fn stage2() -> Self {
        use Operator::*;
        Self {
            keep: 4,
            entries: vec![
                entry(Elite { rank: 0 }, 1),
                entry(Variation { rank: 0 }, 2),
                entry(Variation { rank: 1 }, 2),
                entry(
                    Mutation {
                        rank: 0,
                        probability: STAGE2_MUTATION_PROBABILITY,
                    },
                    2,
                ),
            ],
        }
    }

    /// Children per iteration.
    pub fn children(&self) -> usize {
        self.entries.iter().map(|e| e.count).sum()
    }

    /// The operator of every child slot, in order.
    pub fn expand(&self) -> Vec<Operator> {
        self.entries
            .iter()
            .flat_map(|e| std::iter::repeat_n(e.operator, e.count))
            .collect()
    }

    /// Check the plan; errors name `plan.keep`, `plan.entries[i].…`.
    pub fn check(&self) -> Result<(), ValidationErrors> {
        let mut v = Validator::new();
        v.check(self.keep >= 1, "plan.keep", "must be at least 1");
        let children = self.children();
        v.check(
            children >= 1,
            "plan.entries",
            "must produce at least one child",
        );
        v.check(
            children <= u32::MAX as usize,
            "plan.entries",
            "must produce at most 2^32 - 1 children",
        );
        v.check(
            self.keep <= children.max(1),
            "plan.keep",
            format!("must not exceed the children per iteration ({children})"),
        );
        for (i, e) in self.entries.iter().enumerate() {
            if let Operator::Mutation { probability, .. } = e.operator {
                v.check(
                    (0.0..=1.0).contains(&probability),
                    format!("plan.entries[{i}].operator.probability"),
                    "must be within [0, 1]",
                );
            }
        }
        v.finish(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_presets_match_appendix_b() {
        let s1 = GenerationPlan::stage1();
        assert_eq!((s1.children(), s1.keep), (15, 4));
        let ops = s1.expand();
        assert_eq!(ops[0], Operator::Elite { rank: 0 });
        let count = |f: &dyn Fn(&Operator) -> bool| ops.iter().filter(|o| f(o)).count();
        assert_eq!(count(&|o| *o == Operator::Variation { rank: 0 }), 4);
        assert_eq!(count(&|o| *o == Operator::Variation { rank: 1 }), 2);
        assert_eq!(count(&|o| matches!(o, Operator::Combine(_))), 8);
        s1.check().unwrap();

        let s2 = GenerationPlan::stage2();
        assert_eq!((s2.children(), s2.keep), (7, 4));
        let ops = s2.expand();
        assert_eq!(
            ops.iter()
                .filter(|o| matches!(o, Operator::Mutation { .. }))
                .count(),
            2
        );
        assert_eq!(
            ops.iter()
                .filter(|o| matches!(o, Operator::Variation { .. }))
                .count(),
            4
        );
        s2.check().unwrap();
    }

    #[test]
    fn a_bad_plan_names_the_field_and_the_rule() {
        let plan = GenerationPlan {
            keep: 5,
            entries: vec![entry(
                Operator::Mutation {
                    rank: 0,
                    probability: f64::NAN,
                },
                2,
            )],
        };
        let e = plan.check().unwrap_err().to_string();
        assert!(
            e.contains("plan.keep: must not exceed the children per iteration (2)"),
            "{e}"
        );
        assert!(
            e.contains("plan.entries[0].operator.probability: must be within [0, 1]"),
            "{e}"
        );
        let empty = GenerationPlan {
            keep: 0,
            entries: vec![],
        };
        let e = empty.check().unwrap_err().to_string();
        assert!(e.contains("plan.keep: must be at least 1"), "{e}");
        assert!(
            e.contains("plan.entries: must produce at least one child"),
            "{e}"
        );
    }
}
