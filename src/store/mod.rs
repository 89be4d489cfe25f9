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
//! results stored in the earlier four-table format are converted by `operations/legacy.rs` on
//! open. The files: the vocabulary at the top (ids, rows, errors, timestamps, submissions),
//! `connection/` (the backends, their health and the [`Store`] handle) and `operations/` (what
//! the service does with its jobs: queue, results, lookups, metrics, conversion).

#[macro_use]
mod records;
#[macro_use]
mod submit;
#[macro_use]
mod connection;
mod begin_write;
mod error;
mod id;
mod operations;
#[cfg(test)]
#[path = "../../tests/support/test_db.rs"]
mod test_db;
mod timestamp;

pub use connection::backend::{BUSY_TIMEOUT, Dialect};
pub use connection::handle::Store;
pub use connection::health::{ACQUIRE_TIMEOUT, RETRY_AFTER_S, StorageHealth, Unavailable};
pub use error::{StoreError, StoreResult};
pub use id::{BadJobId, JobId};
pub use operations::jobs::{CancelOutcome, JobFilter};
pub use operations::metrics::{EnergyAggregate, EnergyWindow};
pub use operations::queue::{ClaimedJob, HeartbeatOutcome, Lease};
pub use operations::results::{StoredPlan, StoredResult};
pub use records::{JobRecord, JobState};
pub use submit::{NewJob, SubmitOutcome};
pub use timestamp::{now_text, time_text};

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
