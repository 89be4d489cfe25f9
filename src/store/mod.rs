//! Durable storage in SQLite through sqlx: WAL, `synchronous=FULL` (a 202 is a promise), a busy
//! timeout and foreign keys; one writer connection (SQLite has one writer anyway) and a pool of
//! readers. Every write transaction that reads first starts with `BEGIN IMMEDIATE` so it takes
//! the write lock up front instead of failing with SQLITE_BUSY half-way.

mod jobs;
mod metrics;
mod queue;
mod results;

pub use jobs::{CancelOutcome, JobFilter, JobRecord, JobState, NewJob, SubmitOutcome};
pub use metrics::{EnergyAggregate, EnergyWindow};
pub use queue::{ClaimedJob, HeartbeatOutcome, Lease};
pub use results::StoredTrajectory;

use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::str::FromStr;
use std::time::Duration;

/// Errors of the storage layer.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("database migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A value that would be stored is NaN/∞ (it would become `null`).
    #[error("refusing to store a non-finite number: {0}")]
    NonFinite(String),
    /// A value that would be stored breaks a rule of the schema.
    #[error("refusing to store an invalid value: {0}")]
    Invalid(String),
    /// A stored row cannot be decoded.
    #[error("corrupt row in {table}: {detail}")]
    Corrupt { table: &'static str, detail: String },
}

pub type StoreResult<T> = Result<T, StoreError>;

/// Handle on the database; cheap to clone.
#[derive(Clone, Debug)]
pub struct Store {
    writer: SqlitePool,
    readers: SqlitePool,
}

/// How long a connection waits for the write lock before SQLITE_BUSY.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

impl Store {
    /// Open (creating if missing) the database at `url` (`sqlite://path` or `sqlite::memory:`
    /// is not supported: readers and the writer must share a file) and run the migrations.
    pub async fn open(url: &str, readers: u32) -> StoreResult<Self> {
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true);
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .acquire_timeout(Duration::from_secs(30))
            .connect_with(options.clone())
            .await?;
        sqlx::migrate!("./migrations").run(&writer).await?;
        let readers = SqlitePoolOptions::new()
            .max_connections(readers.max(1))
            .acquire_timeout(Duration::from_secs(30))
            .connect_with(options.read_only(true))
            .await?;
        Ok(Self { writer, readers })
    }

    /// Close both pools (waits for connections in use to be returned).
    pub async fn close(&self) {
        self.writer.close().await;
        self.readers.close().await;
    }

    /// Read a pragma through the writer (used by tests to check the connection settings).
    pub async fn pragma(&self, name: &str) -> StoreResult<String> {
        let allowed = [
            "journal_mode",
            "synchronous",
            "foreign_keys",
            "busy_timeout",
        ];
        if !allowed.contains(&name) {
            return Err(StoreError::Corrupt {
                table: "pragma",
                detail: format!("pragma {name} is not readable here"),
            });
        }
        use sqlx::Row;
        let sql = sqlx::AssertSqlSafe(format!("PRAGMA {name}"));
        let row = sqlx::query(sql).fetch_one(&self.writer).await?;
        if let Ok(text) = row.try_get::<String, _>(0) {
            return Ok(text);
        }
        Ok(row.try_get::<i64, _>(0)?.to_string())
    }
}

/// Current time in the stored format: UTC, microseconds, fixed width.
pub fn now_text() -> String {
    time_text(chrono::Utc::now())
}

/// `t` in the stored format `YYYY-MM-DDTHH:MM:SS.ffffffZ`.
pub fn time_text(t: chrono::DateTime<chrono::Utc>) -> String {
    t.format("%Y-%m-%dT%H:%M:%S%.6fZ").to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_times_have_a_fixed_width_and_sort_as_text() {
        let a = chrono::DateTime::from_timestamp(1_700_000_000, 5_000).unwrap();
        let b = chrono::DateTime::from_timestamp(1_700_000_000, 50_000_000).unwrap();
        assert_eq!(time_text(a), "2023-11-14T22:13:20.000005Z");
        assert_eq!(time_text(a).len(), time_text(b).len());
        assert!(time_text(a) < time_text(b));
    }

    #[tokio::test]
    async fn a_new_database_uses_wal_full_sync_and_foreign_keys() {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("t.db").display());
        let store = Store::open(&url, 2).await.unwrap();
        assert_eq!(store.pragma("journal_mode").await.unwrap(), "wal");
        assert_eq!(store.pragma("synchronous").await.unwrap(), "2");
        assert_eq!(store.pragma("foreign_keys").await.unwrap(), "1");
        assert_eq!(store.pragma("busy_timeout").await.unwrap(), "5000");
        store.close().await;
    }
}

#[cfg(test)]
mod queue_tests;
