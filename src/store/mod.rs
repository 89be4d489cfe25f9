//! Durable storage through sqlx, on one of two backends behind the same [`Store`] methods and
//! the same SQL (placeholders `$n`, which both drivers accept):
//!
//! * **SQLite** (the embedded default, `sqlite://path`): WAL, `synchronous=FULL` (a 202 is a
//!   promise), a busy timeout and foreign keys; one writer connection (SQLite has one writer
//!   anyway) and a pool of readers. Every write transaction that reads first starts with
//!   `BEGIN IMMEDIATE` so it takes the write lock up front instead of failing with SQLITE_BUSY
//!   half-way. One process per file: start-up recovery re-queues every job left running.
//! * **PostgreSQL** (`postgres://…`): one pool shared by several replicas. Claims lock the
//!   oldest queued row with `FOR UPDATE SKIP LOCKED`, so replicas never wait for each other nor
//!   take the same job; a crashed replica's jobs are rescued once their lease expires, and
//!   start-up recovery touches only expired leases (other replicas' jobs are alive).
//!
//! Migrations live in `migrations/sqlite` and `migrations/postgres` with the same versions;
//! results stored in the earlier four-table format are converted by `legacy.rs` on open.

#[macro_use]
mod backend;
#[macro_use]
mod jobs;
mod group_commit;
mod health;
mod id;
mod legacy;
mod metrics;
mod queue;
mod results;
#[cfg(test)]
#[path = "../../tests/support/test_db.rs"]
mod test_db;

pub use backend::Dialect;
pub use health::{ACQUIRE_TIMEOUT, RETRY_AFTER_S, StorageHealth, Unavailable};
pub use id::{BadJobId, JobId};
pub use jobs::{CancelOutcome, JobFilter, JobRecord, JobState, NewJob, SubmitOutcome};
pub use metrics::{EnergyAggregate, EnergyWindow};
pub use queue::{ClaimedJob, HeartbeatOutcome, Lease};
pub use results::StoredResult;

use backend::Backend;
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
    backend: Backend,
    health: std::sync::Arc<StorageHealth>,
}

/// How long a connection waits for the write lock before SQLITE_BUSY.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

impl Store {
    /// Open the database at `url` and run its migrations: `sqlite://path` (created if missing;
    /// `sqlite::memory:` is not supported: readers and the writer must share a file) or
    /// `postgres://…` / `postgresql://…` (the database must exist). `connections` sizes the
    /// reader pool (SQLite) or the whole pool (PostgreSQL, plus two for writes).
    pub async fn open(url: &str, connections: u32) -> StoreResult<Self> {
        let store = Self {
            backend: Backend::open(url, connections).await?,
            health: Default::default(),
        };
        ::metrics::gauge!("mmplan_storage_available").set(1.0);
        let (converted, failed) = store.convert_old_results().await?;
        if converted + failed > 0 {
            tracing::warn!(
                converted,
                failed,
                "converted results stored by an earlier version into plan records"
            );
        }
        Ok(store)
    }

    /// Which backend this store runs on.
    pub fn dialect(&self) -> Dialect {
        self.backend.dialect()
    }

    /// True when several processes may share this database (PostgreSQL): jobs left running
    /// may belong to a live replica, so only expired leases are recovered.
    pub fn is_shared(&self) -> bool {
        self.dialect() == Dialect::Postgres
    }

    /// Close the pools (waits for connections in use to be returned).
    pub async fn close(&self) {
        self.backend.close().await;
    }

    /// Read a SQLite pragma through the writer (used by tests to check the connection
    /// settings); an error on PostgreSQL.
    pub async fn pragma(&self, name: &str) -> StoreResult<String> {
        self.backend.pragma(name).await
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
