//! Results of succeeded jobs: one [`PlanRecord`] per job (its plan result, gzip-compressed
//! JSON; the job is the job's canonical document, stored once in `jobs`) and its row of
//! energy metrics, written in one transaction together with the state change. Every
//! representation a client downloads is rendered from the record ([`crate::render`]).

use super::queue::Lease;
use crate::job::Job;
use crate::planning::Progress;
use crate::planning::optimized::Truncation;
use crate::render::{EnergySummary, PlanRecord, RecordError, energy_summary};
use crate::store::JobId;
use crate::store::begin_write::BeginWrite;
use crate::store::connection::handle::Store;
use crate::store::error::{StoreError, StoreResult};
use crate::store::records::finite_json;
use crate::store::timestamp::now_text;
use std::sync::Arc;

/// A plan record encoded for storage (CPU work: a record holds megabytes of samples, so the
/// worker encodes it on the planning thread, not on the async runtime).
#[derive(Debug, Clone)]
pub struct StoredResult {
    record_gzip: Vec<u8>,
    energy: EnergySummary,
    truncated: Option<Truncation>,
}

impl StoredResult {
    /// Check and encode `record`; a non-finite number anywhere is refused.
    pub fn encode(record: &PlanRecord) -> Result<Self, RecordError> {
        Ok(StoredResult {
            record_gzip: record.encode()?.gzip,
            energy: energy_summary(&record.result),
            truncated: record
                .result
                .plan
                .optimization
                .as_ref()
                .and_then(|o| o.truncated.clone()),
        })
    }

    /// How the time budget cut the plan short, if it did.
    pub fn truncated(&self) -> Option<&Truncation> {
        self.truncated.as_ref()
    }

    /// Bytes this result adds to the database (the record; the metrics row is a few more).
    pub fn stored_bytes(&self) -> usize {
        self.record_gzip.len()
    }
}

impl Store {
    /// Store the result of an owned job and mark it succeeded, atomically, with its final
    /// `progress` (kept as it was if `None`); false (and nothing written) when the job is no
    /// longer owned by this lease.
    pub async fn complete(
        &self,
        lease: Lease<'_>,
        result: &StoredResult,
        planning_s: f64,
        progress: Option<&Progress>,
    ) -> StoreResult<bool> {
        let progress = progress.map(|p| finite_json(p, "progress")).transpose()?;
        let truncated = match &result.truncated {
            Some(t) if !(t.used_s.is_finite() && t.budget_s.is_finite()) => {
                return Err(StoreError::NonFinite(format!("truncated = {t:?}")));
            }
            Some(t) => Some(serde_json::to_string(t).expect("a truncation serialises")),
            None => None,
        };
        let now = now_text();
        let id = lease.id.to_string();
        let e = &result.energy;
        let planning_s = if planning_s.is_finite() {
            planning_s
        } else {
            0.0
        };
        on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            let owned = sqlx::query(
                "UPDATE jobs SET state = 'succeeded', finished_at = $1, updated_at = $1, \
                 lease_owner = NULL, lease_expires_at = NULL, failure_reason = NULL, \
                 progress = COALESCE($5, progress), truncated = $6 \
                 WHERE id = $2 AND attempts = $3 AND state = 'running' AND lease_owner = $4",
            )
            .bind(&now)
            .bind(&id)
            .bind(i64::from(lease.attempt))
            .bind(lease.owner)
            .bind(&progress)
            .bind(&truncated)
            .execute(&mut *tx)
            .await?
            .rows_affected()
                == 1;
            if !owned {
                tx.rollback().await?;
                return Ok(false);
            }
            sqlx::query(
                "INSERT INTO plan_records (job_id, record_gzip, created_at) VALUES ($1, $2, $3)",
            )
            .bind(&id)
            .bind(&result.record_gzip)
            .bind(&now)
            .execute(&mut *tx)
            .await?;
            sqlx::query(
                "INSERT INTO energy_metrics (job_id, finished_at, planner, total_j, arm_j, \
                 platform_j, benchmark_j, saving, duration_s) \
                 SELECT $1, $2, planner, $3, $4, $5, $6, $7, $8 FROM jobs WHERE id = $1",
            )
            .bind(&id)
            .bind(&now)
            .bind(e.total_j)
            .bind(e.arm_j)
            .bind(e.platform_j)
            .bind(e.benchmark_j)
            .bind(e.saving)
            .bind(planning_s)
            .execute(&mut *tx)
            .await?;
            tx.commit().await?;
        });
        Ok(true)
    }

    /// The stored plan of a succeeded job: its canonical document and its encoded record.
    pub async fn stored_plan(&self, id: JobId) -> StoreResult<Option<StoredPlan>> {
        let row: Option<(String, Vec<u8>)> = on_reader!(self, |db| {
            sqlx::query_as(
                "SELECT j.document, r.record_gzip FROM plan_records r \
                 JOIN jobs j ON j.id = r.job_id WHERE r.job_id = $1",
            )
            .bind(id.to_string())
            .fetch_optional(db)
            .await?
        });
        Ok(row.map(|(document, record_gzip)| StoredPlan {
            document: document.into(),
            record_gzip,
        }))
    }
}

/// A succeeded job's plan as stored: the job's canonical document and its encoded record.
#[derive(Debug, Clone)]
pub struct StoredPlan {
    /// The canonical job document, as validated on submission.
    pub document: Arc<str>,
    record_gzip: Vec<u8>,
}

impl StoredPlan {
    /// The record, joined with `job` (the job of [`Self::document`]): decompressed and
    /// parsed, megabytes of JSON — CPU work for a blocking thread, not the async runtime.
    pub fn decode(&self, job: Job) -> StoreResult<PlanRecord> {
        PlanRecord::decode(&self.record_gzip, job).map_err(corrupt)
    }
}

fn corrupt(detail: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        table: "plan_records",
        detail: detail.to_string(),
    }
}
