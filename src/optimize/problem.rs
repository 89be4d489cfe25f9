//! What a stage hands the engine: the [`Problem`] (variables and a cost function with graded
//! penalties) and, optionally, a [`SegmentCombiner`] that builds the problem-specific
//! children of the first algorithm (4.3.3: "combinations … between configurations and paths
//! based on the total cost or costs of individual segments").

use super::evaluation::Evaluation;
use super::population::GenerationView;
use super::variables::{SearchBounds, VariableSpec};
use super::variation::VariationContext;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A black-box minimization problem over indexed variables (4.18).
///
/// Contract: `evaluate` is a pure function of `x` — the scratch is workspace only and must
/// not carry information from one evaluation to the next — otherwise the result depends on
/// the thread schedule and determinism is lost.
pub trait Problem: Sync {
    /// Per-worker workspace (trajectory buffers, robot data, …), created once per thread.
    type Scratch: Send;

    /// The variables; must not change during a run.
    fn variables(&self) -> &[VariableSpec];

    fn new_scratch(&self) -> Self::Scratch;

    /// Cost and penalty of the candidate with variable values `x` (one per variable): a
    /// function of `x` alone (the scratch is workspace only), since candidates are evaluated
    /// on any thread and one evaluated before is not evaluated again.
    fn evaluate(&self, x: &[f64], scratch: &mut Self::Scratch) -> Evaluation;

    /// Number of segments the evaluation reports in [`Evaluation::segment_costs`].
    fn segments(&self) -> usize {
        1
    }

    /// The problem-specific combination operator, if any. Without one, the plan's
    /// [`crate::optimize::Operator::Combine`] slots fall back to crossover plus variation.
    fn combiner(&self) -> Option<&dyn SegmentCombiner> {
        None
    }

    /// Narrow the search range after an evaluation (Appendix B: "i_o+ is reduced if q+ is
    /// exceeded and i_o− is increased if q− is exceeded"). Called once per evaluated
    /// candidate after each generation, sequentially in candidate order, so it is
    /// deterministic. The default narrows nothing.
    fn restrict_search(
        &self,
        _indices: &[u32],
        _x: &[f64],
        _eval: &Evaluation,
        _bounds: &mut SearchBounds,
    ) {
    }
}

/// The problem-specific children of Appendix B's stage-1 list. The engine names the recipes;
/// the problem knows which variables form a segment's configuration and path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CombineRecipe {
    /// "the best configurations and paths as straight line".
    StraightLinePaths,
    /// "combining the configurations of the best solution with paths of the best segments",
    /// with or without "a small variation".
    BestConfigsWithBestSegmentPaths { vary_paths: bool },
    /// "combining the best solutions per segment", with or without "a small variation of
    /// the path".
    BestPerSegment { vary_paths: bool },
    /// "combining the best configuration per segment with a random path".
    BestConfigPerSegmentRandomPaths,
}

/// Builds problem-specific children from the previous generation.
pub trait SegmentCombiner: Sync {
    /// Write the child for `recipe` into `child` (pre-filled with the best parent's indices).
    /// Return `false` when the recipe cannot be applied (e.g. no segment scores yet); the
    /// engine then uses crossover plus variation instead. The engine clamps `child` into the
    /// current search bounds afterwards.
    fn combine(
        &self,
        recipe: CombineRecipe,
        generation: &GenerationView<'_>,
        tools: &mut CombineTools<'_>,
        child: &mut [u32],
    ) -> bool;
}

/// Random stream and the engine's variation operators, for use inside
/// [`SegmentCombiner::combine`].
pub struct CombineTools<'a> {
    pub(crate) rng: &'a mut ChaCha8Rng,
    pub(crate) bounds: &'a SearchBounds,
    pub(crate) variation: VariationContext,
}

impl CombineTools<'_> {
    /// The child's own deterministic random stream.
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        self.rng
    }

    pub fn bounds(&self) -> &SearchBounds {
        self.bounds
    }

    /// Apply the small random variation (4.19) to variable `var` of `child`.
    pub fn vary(&mut self, child: &mut [u32], var: usize) {
        child[var] = self
            .variation
            .vary_index(self.rng, self.bounds, var, child[var]);
    }

    /// Draw variable `var` of `child` uniformly from its current range.
    pub fn randomize(&mut self, child: &mut [u32], var: usize) {
        child[var] = super::operators::random_index(self.rng, self.bounds, var);
    }
}
