//! Results of succeeded jobs: plan, trajectory (gzip-compressed JSON), convergence history
//! and energy metrics, written in one transaction together with the state change.

use super::backend::BeginWrite;
use super::queue::Lease;
use super::{Store, StoreError, StoreResult, now_text};
use crate::jobs::JobId;
use crate::jobs::engine::{Artifact, EnergySummary, PlanOutput, Progress};
use crate::jobs::trajectory::TrajectoryTable;
use flate2::Compression;
use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};

/// A stored trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredTrajectory {
    pub table: TrajectoryTable,
    pub sample_count: u64,
    pub duration_s: f64,
}

/// Serialise progress for storage, refusing NaN/∞ (they would be written as `null`).
pub(super) fn finite_json(progress: &Progress, what: &str) -> StoreResult<String> {
    if let Some(cost) = progress.best_cost
        && !cost.is_finite()
    {
        return Err(StoreError::NonFinite(format!("{what}.best_cost = {cost}")));
    }
    Ok(serde_json::to_string(progress).expect("progress serialises"))
}

fn check_energy(e: &EnergySummary) -> StoreResult<()> {
    let values = [
        ("total_j", Some(e.total_j)),
        ("arm_j", Some(e.arm_j)),
        ("platform_j", Some(e.platform_j)),
        ("benchmark_j", e.benchmark_j),
        ("saving", e.saving),
    ];
    for (name, v) in values {
        if let Some(v) = v
            && !v.is_finite()
        {
            return Err(StoreError::NonFinite(format!("energy.{name} = {v}")));
        }
    }
    Ok(())
}

fn check_artifact_names(artifacts: &[Artifact]) -> StoreResult<()> {
    for (i, a) in artifacts.iter().enumerate() {
        let well_formed = !a.name.is_empty()
            && a.name.len() <= 64
            && a.name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b"._-".contains(&b));
        if !well_formed || artifacts[..i].iter().any(|b| b.name == a.name) {
            return Err(StoreError::Invalid(format!(
                "artifacts[{i}].name = {:?}: must be unique, 1 to 64 of [a-z0-9._-]",
                a.name
            )));
        }
    }
    Ok(())
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = GzEncoder::new(Vec::with_capacity(bytes.len() / 4), Compression::fast());
    enc.write_all(bytes).expect("writing to memory");
    enc.finish().expect("writing to memory")
}

fn gunzip(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    GzDecoder::new(bytes).read_to_end(&mut out)?;
    Ok(out)
}

fn corrupt(table: &'static str, detail: impl std::fmt::Display) -> StoreError {
    StoreError::Corrupt {
        table,
        detail: detail.to_string(),
    }
}

/// A job's output checked and encoded for storage: every number finite, artifact names valid,
/// the trajectory and artifacts gzip-compressed. That is CPU work (a plan's trajectory is
/// megabytes of JSON), so the worker does it on a blocking thread, not on the async runtime.
#[derive(Debug, Clone)]
pub struct EncodedResult {
    plan: String,
    history: String,
    energy: EnergySummary,
    sample_count: i64,
    duration_s: f64,
    table_gzip: Vec<u8>,
    /// (name, media type, gzip body)
    artifacts: Vec<(String, String, Vec<u8>)>,
}

impl EncodedResult {
    /// Check and encode `output`; NaN/∞ anywhere is refused (it would be stored as `null`).
    pub fn encode(output: &PlanOutput) -> StoreResult<Self> {
        output
            .trajectory
            .validate()
            .map_err(|e| StoreError::NonFinite(format!("trajectory: {e}")))?;
        check_energy(&output.energy)?;
        check_artifact_names(&output.artifacts)?;
        let table = serde_json::to_vec(&output.trajectory).expect("a table serialises");
        Ok(EncodedResult {
            plan: output.plan.to_string(),
            history: output.history.to_string(),
            energy: output.energy,
            sample_count: output.trajectory.samples.len() as i64,
            duration_s: output.trajectory.duration_s(),
            table_gzip: gzip(&table),
            artifacts: output
                .artifacts
                .iter()
                .map(|a| (a.name.clone(), a.media_type.clone(), gzip(&a.body)))
                .collect(),
        })
    }
}

impl Store {
    /// [`EncodedResult::encode`] on the calling thread, then [`Store::complete_encoded`].
    pub async fn complete(
        &self,
        lease: Lease<'_>,
        output: &PlanOutput,
        planning_s: f64,
    ) -> StoreResult<bool> {
        let encoded = EncodedResult::encode(output)?;
        self.complete_encoded(lease, &encoded, planning_s, None)
            .await
    }

    /// Store the encoded output of an owned job and mark it succeeded, atomically, with its
    /// final `progress` (kept as it was if `None`); false (and nothing written) when the job
    /// is no longer owned by this lease.
    pub async fn complete_encoded(
        &self,
        lease: Lease<'_>,
        output: &EncodedResult,
        planning_s: f64,
        progress: Option<&Progress>,
    ) -> StoreResult<bool> {
        let progress = progress.map(|p| finite_json(p, "progress")).transpose()?;
        let now = now_text();
        let id = lease.id.to_string();
        let e = &output.energy;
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
                 progress = COALESCE($5, progress) \
                 WHERE id = $2 AND attempts = $3 AND state = 'running' AND lease_owner = $4",
            )
            .bind(&now)
            .bind(&id)
            .bind(i64::from(lease.attempt))
            .bind(lease.owner)
            .bind(&progress)
            .execute(&mut *tx)
            .await?
            .rows_affected()
                == 1;
            if !owned {
                tx.rollback().await?;
                return Ok(false);
            }
            sqlx::query("INSERT INTO results (job_id, plan, created_at) VALUES ($1, $2, $3)")
                .bind(&id)
                .bind(&output.plan)
                .bind(&now)
                .execute(&mut *tx)
                .await?;
            sqlx::query(
                "INSERT INTO trajectories (job_id, sample_count, duration_s, table_gzip) \
                 VALUES ($1, $2, $3, $4)",
            )
            .bind(&id)
            .bind(output.sample_count)
            .bind(output.duration_s)
            .bind(&output.table_gzip)
            .execute(&mut *tx)
            .await?;
            sqlx::query("INSERT INTO histories (job_id, history) VALUES ($1, $2)")
                .bind(&id)
                .bind(&output.history)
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
            for (name, media_type, body_gzip) in &output.artifacts {
                sqlx::query(
                    "INSERT INTO artifacts (job_id, name, media_type, body_gzip) \
                     VALUES ($1, $2, $3, $4)",
                )
                .bind(&id)
                .bind(name)
                .bind(media_type)
                .bind(body_gzip)
                .execute(&mut *tx)
                .await?;
            }
            tx.commit().await?;
        });
        Ok(true)
    }

    /// A named artifact of a succeeded job, decompressed.
    pub async fn artifact(&self, id: JobId, name: &str) -> StoreResult<Option<Artifact>> {
        let row: Option<(String, Vec<u8>)> = on_reader!(self, |db| {
            sqlx::query_as(
                "SELECT media_type, body_gzip FROM artifacts WHERE job_id = $1 AND name = $2",
            )
            .bind(id.to_string())
            .bind(name)
            .fetch_optional(db)
            .await?
        });
        let Some((media_type, body_gzip)) = row else {
            return Ok(None);
        };
        Ok(Some(Artifact {
            name: name.to_string(),
            media_type,
            body: gunzip(&body_gzip).map_err(|e| corrupt("artifacts", e))?,
        }))
    }

    /// The plan of a succeeded job.
    pub async fn plan(&self, id: JobId) -> StoreResult<Option<serde_json::Value>> {
        self.json_column("SELECT plan FROM results WHERE job_id = $1", "results", id)
            .await
    }

    /// The convergence history of a succeeded job.
    pub async fn history(&self, id: JobId) -> StoreResult<Option<serde_json::Value>> {
        self.json_column(
            "SELECT history FROM histories WHERE job_id = $1",
            "histories",
            id,
        )
        .await
    }

    async fn json_column(
        &self,
        sql: &'static str,
        table: &'static str,
        id: JobId,
    ) -> StoreResult<Option<serde_json::Value>> {
        let text: Option<String> = on_reader!(self, |db| {
            sqlx::query_scalar(sql)
                .bind(id.to_string())
                .fetch_optional(db)
                .await?
        });
        text.map(|t| serde_json::from_str(&t).map_err(|e| corrupt(table, e)))
            .transpose()
    }

    /// The trajectory of a succeeded job, decompressed and parsed on a blocking thread
    /// (megabytes of JSON: CPU work that must not stall the async runtime).
    pub async fn trajectory(&self, id: JobId) -> StoreResult<Option<StoredTrajectory>> {
        let row: Option<(i64, f64, Vec<u8>)> = on_reader!(self, |db| {
            sqlx::query_as(
                "SELECT sample_count, duration_s, table_gzip FROM trajectories WHERE job_id = $1",
            )
            .bind(id.to_string())
            .fetch_optional(db)
            .await?
        });
        let Some((sample_count, duration_s, table_gzip)) = row else {
            return Ok(None);
        };
        let table = tokio::task::spawn_blocking(move || {
            let json = gunzip(&table_gzip).map_err(|e| corrupt("trajectories", e))?;
            serde_json::from_slice(&json).map_err(|e| corrupt("trajectories", e))
        })
        .await
        .map_err(|e| corrupt("trajectories", format!("decoding task: {e}")))??;
        Ok(Some(StoredTrajectory {
            table,
            sample_count: sample_count as u64,
            duration_s,
        }))
    }
}
