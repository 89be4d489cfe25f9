//! Conversion of results stored by earlier versions into plan records, run once when the
//! store opens. Earlier versions kept a succeeded job's result in four tables: `results`
//! (the plan resource), `trajectories` (gzip of the sample table), `histories` (the
//! convergence JSON) and `artifacts` (plots and `plan-model.json`, the plan without its
//! samples). A record is rebuilt from the job's document, the plan model and the sample
//! table (the tool pose recomputed by forward kinematics, as the planner computed it), and
//! the history; the benchmark plan was not kept, so converted records have none (their
//! saving stays in the plan). Jobs whose result cannot be converted are failed with the
//! reason. The old tables are then dropped, in the same transaction.

use crate::job::{Job, JobDocument, JobLimits};
use crate::planning::optimized::ConvergenceHistory;
use crate::planning::{Plan, PlanResult};
use crate::render::{PlanRecord, TrajectoryTable, gunzip};
use crate::store::begin_write::BeginWrite;
use crate::store::connection::backend::Dialect;
use crate::store::connection::handle::Store;
use crate::store::error::StoreResult;
use crate::store::timestamp::now_text;
use sqlx::Row;

/// The tables of the earlier format, dropped once converted (children first).
const OLD_TABLES: [&str; 4] = ["artifacts", "histories", "trajectories", "results"];

/// One stored result of the earlier format.
struct OldResult {
    document: String,
    table_gzip: Option<Vec<u8>>,
    history: Option<String>,
    plan_model_gzip: Option<Vec<u8>>,
}

const SELECT_OLD: &str = "SELECT j.document, t.table_gzip, h.history, a.body_gzip \
     FROM results r JOIN jobs j ON j.id = r.job_id \
     LEFT JOIN trajectories t ON t.job_id = r.job_id \
     LEFT JOIN histories h ON h.job_id = r.job_id \
     LEFT JOIN artifacts a ON a.job_id = r.job_id AND a.name = 'plan-model.json' \
     WHERE r.job_id = $1";

fn exists_sql(dialect: Dialect) -> &'static str {
    match dialect {
        Dialect::Sqlite => "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = $1",
        Dialect::Postgres => {
            "SELECT count(*) FROM information_schema.tables \
             WHERE table_schema = current_schema() AND table_name = $1"
        }
    }
}

impl OldResult {
    fn convert(self) -> Result<PlanRecord, String> {
        let document: JobDocument =
            serde_json::from_str(&self.document).map_err(|e| format!("job document: {e}"))?;
        let job = Job::from_document(document, &JobLimits::NONE)
            .map_err(|e| format!("job document: {e}"))?;
        let model = self.plan_model_gzip.ok_or("no plan model was stored")?;
        let model = gunzip(&model).map_err(|e| format!("plan model: {e}"))?;
        let mut plan: Plan =
            serde_json::from_slice(&model).map_err(|e| format!("plan model: {e}"))?;
        if plan.samples.is_empty() {
            let table = self.table_gzip.ok_or("no trajectory was stored")?;
            let table = gunzip(&table).map_err(|e| format!("trajectory: {e}"))?;
            let table: TrajectoryTable =
                serde_json::from_slice(&table).map_err(|e| format!("trajectory: {e}"))?;
            plan.samples = table.to_samples(job.robot());
        }
        let history: ConvergenceHistory = match self.history {
            Some(text) => serde_json::from_str(&text).map_err(|e| format!("history: {e}"))?,
            None => ConvergenceHistory::default(),
        };
        Ok(PlanRecord {
            job,
            result: PlanResult {
                plan,
                history,
                benchmark: None,
            },
        })
    }
}

impl Store {
    /// Convert every result of the earlier format into a plan record and drop the old
    /// tables; returns (converted, failed). Does nothing once the old tables are gone.
    pub(in crate::store) async fn convert_old_results(&self) -> StoreResult<(u64, u64)> {
        let (mut converted, mut failed) = (0, 0);
        on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            if dialect == Dialect::Postgres {
                // Replicas opening together: one converts, the others wait and find nothing.
                sqlx::query("SELECT pg_advisory_xact_lock(5050001)")
                    .execute(&mut *tx)
                    .await?;
            }
            let present: i64 = sqlx::query_scalar(exists_sql(dialect))
                .bind("results")
                .fetch_one(&mut *tx)
                .await?;
            if present == 0 {
                tx.rollback().await?;
                return Ok((0, 0));
            }
            let ids: Vec<String> = sqlx::query_scalar("SELECT job_id FROM results ORDER BY job_id")
                .fetch_all(&mut *tx)
                .await?;
            let now = now_text();
            for id in &ids {
                let row = sqlx::query(SELECT_OLD).bind(id).fetch_one(&mut *tx).await?;
                let old = OldResult {
                    document: row.try_get(0)?,
                    table_gzip: row.try_get(1)?,
                    history: row.try_get(2)?,
                    plan_model_gzip: row.try_get(3)?,
                };
                let encoded = old
                    .convert()
                    .and_then(|r| r.encode().map_err(|e| e.to_string()));
                match encoded {
                    Ok(encoded) => {
                        sqlx::query(
                            "INSERT INTO plan_records (job_id, record_gzip, created_at) \
                             VALUES ($1, $2, $3)",
                        )
                        .bind(id)
                        .bind(&encoded.gzip)
                        .bind(&now)
                        .execute(&mut *tx)
                        .await?;
                        converted += 1;
                    }
                    Err(reason) => {
                        tracing::warn!(job = %id, %reason, "a stored result could not be converted");
                        sqlx::query(
                            "UPDATE jobs SET state = 'failed', updated_at = $1, failure_reason = $2 \
                             WHERE id = $3",
                        )
                        .bind(&now)
                        .bind(format!(
                            "its result, stored by an earlier version, could not be converted: \
                             {reason}"
                        ))
                        .bind(id)
                        .execute(&mut *tx)
                        .await?;
                        sqlx::query("DELETE FROM energy_metrics WHERE job_id = $1")
                            .bind(id)
                            .execute(&mut *tx)
                            .await?;
                        failed += 1;
                    }
                }
            }
            for table in OLD_TABLES {
                sqlx::query(sqlx::AssertSqlSafe(format!("DROP TABLE IF EXISTS {table}")))
                    .execute(&mut *tx)
                    .await?;
            }
            tx.commit().await?;
        });
        Ok((converted, failed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{gzip, record::case1_benchmark_record};
    use crate::store::JobState;

    /// A SQLite database of the earlier four-table format (migrations 0001–0003) holding
    /// `record` as a succeeded job stored the way earlier versions stored it, plus a job whose
    /// stored result has no plan model.
    async fn old_database(url: &str, record: &PlanRecord) -> (String, String) {
        let dir = tempfile::tempdir().unwrap();
        for name in ["0001_jobs.sql", "0002_job_owner.sql", "0003_artifacts.sql"] {
            let from = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("migrations/sqlite");
            std::fs::copy(from.join(name), dir.path().join(name)).unwrap();
        }
        let options = url
            .parse::<sqlx::sqlite::SqliteConnectOptions>()
            .unwrap()
            .create_if_missing(true);
        let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
        sqlx::migrate::Migrator::new(dir.path())
            .await
            .unwrap()
            .run(&pool)
            .await
            .unwrap();
        let plan = &record.result.plan;
        let document = serde_json::to_string(&record.job.document()).unwrap();
        let table = TrajectoryTable::from_samples(&plan.samples);
        let model = serde_json::to_vec(&plan.without_samples()).unwrap();
        let (good, broken) = (crate::store::JobId::new(), crate::store::JobId::new());
        for id in [good, broken] {
            let id = id.to_string();
            sqlx::query(
                "INSERT INTO jobs (id, document, seed, planner, body_hash, state, attempts, \
                 created_at, updated_at) VALUES ($1, $2, 0, 'benchmark', 'h', 'succeeded', 1, \
                 't', 't')",
            )
            .bind(&id)
            .bind(&document)
            .execute(&pool)
            .await
            .unwrap();
            sqlx::query("INSERT INTO results (job_id, plan, created_at) VALUES ($1, '{}', 't')")
                .bind(&id)
                .execute(&pool)
                .await
                .unwrap();
            sqlx::query(
                "INSERT INTO trajectories (job_id, sample_count, duration_s, table_gzip) \
                 VALUES ($1, 0, 0, $2)",
            )
            .bind(&id)
            .bind(gzip(&serde_json::to_vec(&table).unwrap()))
            .execute(&pool)
            .await
            .unwrap();
            sqlx::query(
                "INSERT INTO histories (job_id, history) VALUES ($1, \
                 '{\"stage1\": [], \"segments\": []}')",
            )
            .bind(&id)
            .execute(&pool)
            .await
            .unwrap();
        }
        sqlx::query(
            "INSERT INTO artifacts (job_id, name, media_type, body_gzip) \
             VALUES ($1, 'plan-model.json', 'application/json', $2)",
        )
        .bind(good.to_string())
        .bind(gzip(&model))
        .execute(&pool)
        .await
        .unwrap();
        pool.close().await;
        (good.to_string(), broken.to_string())
    }

    #[tokio::test]
    async fn results_of_the_earlier_format_become_plan_records_and_the_old_tables_go() {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("old.db").display());
        let record = case1_benchmark_record();
        let (good, broken) = old_database(&url, &record).await;
        let store = Store::open(&url, 2).await.unwrap();
        let converted = store
            .stored_plan(good.parse().unwrap())
            .await
            .unwrap()
            .expect("the result was converted")
            .decode(record.job.clone())
            .unwrap();
        // The samples come back bit for bit (tool pose by forward kinematics).
        assert_eq!(converted.result, record.result);
        let failed = store.job(broken.parse().unwrap()).await.unwrap().unwrap();
        assert_eq!(failed.state, JobState::Failed);
        let reason = failed.failure_reason.unwrap();
        assert!(reason.contains("no plan model was stored"), "{reason}");
        let left: i64 = on_writer!(store, |db, _d| {
            sqlx::query_scalar(
                "SELECT count(*) FROM sqlite_master WHERE name IN \
                 ('results', 'trajectories', 'histories', 'artifacts')",
            )
            .fetch_one(db)
            .await
            .unwrap()
        });
        assert_eq!(left, 0);
        store.close().await;
        // Opening again finds nothing to convert.
        let store = Store::open(&url, 2).await.unwrap();
        assert_eq!(store.convert_old_results().await.unwrap(), (0, 0));
        store.close().await;
    }
}
