//! Aggregates for dashboards and Prometheus: jobs by state, queue depth, energy over a window.

use crate::store::connection::handle::Store;
use crate::store::error::StoreResult;
use crate::store::records::JobState;
use serde::Serialize;

/// A time window `[from, to)` in the stored time format; `None` is unbounded.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EnergyWindow {
    pub from: Option<String>,
    pub to: Option<String>,
    pub planner: Option<String>,
}

/// Energy over the succeeded jobs that finished in a window.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct EnergyAggregate {
    pub jobs: u64,
    pub total_energy_j: f64,
    pub mean_energy_j: Option<f64>,
    pub arm_energy_j: f64,
    pub platform_energy_j: f64,
    /// arm / total over the window (`null` when the total is 0).
    pub arm_fraction: Option<f64>,
    /// Jobs with a benchmark to compare against.
    pub jobs_with_benchmark: u64,
    /// Mean of the per-job saving fraction vs the benchmark.
    pub mean_saving: Option<f64>,
    pub mean_planning_s: Option<f64>,
}

/// count, sum, mean, arm, platform, with benchmark, mean saving, mean planning time.
type AggregateRow = (
    i64,
    f64,
    Option<f64>,
    f64,
    f64,
    i64,
    Option<f64>,
    Option<f64>,
);

impl Store {
    /// Number of jobs in each state (every state listed, zeros included).
    pub async fn jobs_by_state(&self) -> StoreResult<Vec<(JobState, u64)>> {
        let rows: Vec<(String, i64)> = on_reader!(self, |db| {
            sqlx::query_as("SELECT state, count(*) FROM jobs GROUP BY state")
                .fetch_all(db)
                .await?
        });
        Ok(JobState::ALL
            .into_iter()
            .map(|s| {
                let n = rows.iter().find(|(name, _)| name == s.as_str());
                (s, n.map_or(0, |(_, n)| *n as u64))
            })
            .collect())
    }

    /// Jobs waiting to be claimed.
    pub async fn queue_depth(&self) -> StoreResult<u64> {
        let n: i64 = on_reader!(self, |db| {
            sqlx::query_scalar("SELECT count(*) FROM jobs WHERE state = 'queued'")
                .fetch_one(db)
                .await?
        });
        Ok(n as u64)
    }

    /// Aggregate the `energy_dashboard` view over `window`.
    pub async fn energy_aggregate(&self, window: &EnergyWindow) -> StoreResult<EnergyAggregate> {
        let row: AggregateRow = on_reader!(self, |db| {
            sqlx::query_as(
                "SELECT count(*), coalesce(sum(total_j), 0.0), avg(total_j), \
                 coalesce(sum(arm_j), 0.0), coalesce(sum(platform_j), 0.0), count(saving), \
                 avg(saving), avg(planning_s) FROM energy_dashboard \
                 WHERE ($1 IS NULL OR finished_at >= $1) \
                 AND ($2 IS NULL OR finished_at < $2) \
                 AND ($3 IS NULL OR planner = $3)",
            )
            .bind(&window.from)
            .bind(&window.to)
            .bind(&window.planner)
            .fetch_one(db)
            .await?
        });
        let (jobs, total, mean, arm, platform, with_benchmark, saving, planning) = row;
        Ok(EnergyAggregate {
            jobs: jobs as u64,
            total_energy_j: total,
            mean_energy_j: mean,
            arm_energy_j: arm,
            platform_energy_j: platform,
            arm_fraction: (total > 0.0).then(|| arm / total),
            jobs_with_benchmark: with_benchmark as u64,
            mean_saving: saving,
            mean_planning_s: planning,
        })
    }
}
