//! A planned job: the plan, the optimizer's convergence histories and the benchmark plan it
//! is measured against.

use super::optimized::ConvergenceHistory;
use super::plan::Plan;

/// A planned job.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlanResult {
    pub plan: Plan,
    /// The optimizer's convergence histories per stage and segment; empty for the benchmark
    /// planner.
    pub history: ConvergenceHistory,
    /// Optimizer jobs: the benchmark plan of the same job that the saving is measured
    /// against (`None` when the benchmark planner found no feasible plan, and for benchmark
    /// jobs).
    pub benchmark: Option<Plan>,
}

/// An optimized plan against the benchmark plan of the same job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchmarkComparison {
    /// Total energy of the benchmark plan [J].
    pub benchmark_j: f64,
    /// Total energy of the plan [J].
    pub plan_j: f64,
    /// `(benchmark − plan) / benchmark`.
    pub saving: f64,
}

/// The fraction of `benchmark_j` saved by a plan of `plan_j` [J].
pub fn energy_saving(benchmark_j: f64, plan_j: f64) -> f64 {
    (benchmark_j - plan_j) / benchmark_j
}

impl PlanResult {
    /// The plan against its benchmark; `None` without a (feasible) benchmark plan.
    pub fn benchmark_comparison(&self) -> Option<BenchmarkComparison> {
        let benchmark_j = self.benchmark.as_ref()?.energy.total_j();
        let plan_j = self.plan.energy.total_j();
        Some(BenchmarkComparison {
            benchmark_j,
            plan_j,
            saving: energy_saving(benchmark_j, plan_j),
        })
    }
}
