//! What planning a job returns, whichever planner ran: the plan (with its samples), the
//! optimizer's convergence histories and the benchmark plan its saving is measured against.

use super::optimized::ConvergenceHistory;
use super::{Plan, PlanControl, PlanError, plan_benchmark, plan_optimized};
use crate::job::{Job, PlannerKind};
use serde::{Deserialize, Serialize};

/// The result of planning one job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// The plan the job returns, samples included.
    pub plan: Plan,
    /// Convergence per stage and segment; empty for the benchmark planner.
    pub history: ConvergenceHistory,
    /// For optimizer jobs: the benchmark plan of the same job that the saving is measured
    /// against (`None` when the benchmark found no feasible plan, and for benchmark jobs).
    pub benchmark: Option<Plan>,
}

impl PlanResult {
    /// Energy of the benchmark plan [J], when there is one to compare with.
    pub fn benchmark_energy_j(&self) -> Option<f64> {
        self.benchmark.as_ref().map(|b| b.energy.total_j())
    }

    /// Saving against the benchmark, a fraction of its energy: (benchmark − plan)/benchmark
    /// (`None` without a benchmark that uses energy).
    pub fn saving(&self) -> Option<f64> {
        self.benchmark_energy_j()
            .filter(|b| *b > 0.0)
            .map(|b| (b - self.plan.energy.total_j()) / b)
    }
}

/// Plan `job` with the planner it asks for.
pub fn plan(job: &Job, control: PlanControl<'_>) -> Result<PlanResult, PlanError> {
    match job.planner().kind() {
        PlannerKind::Benchmark => Ok(PlanResult {
            plan: plan_benchmark(job)?,
            history: ConvergenceHistory::default(),
            benchmark: None,
        }),
        PlannerKind::Optimized => {
            let out = plan_optimized(job, control)?;
            Ok(PlanResult {
                plan: out.plan,
                history: out.history,
                benchmark: out.benchmark,
            })
        }
    }
}
