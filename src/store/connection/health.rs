//! Whether the storage can be used: which errors mean "unavailable" (a full disk, a read-only
//! or failing file system, a lost, refused or timed-out connection) rather than a bug, and the
//! state the service keeps about it. A failure marks the storage unavailable; a write that
//! commits again (a claim, or the write probe of `/readyz`) marks it available. Exported as
//! the gauge `mmplan_storage_available` (1 or 0) and the counter
//! `mmplan_storage_unavailable_total{cause}`.

use crate::store::error::StoreError;
use sqlx::error::DatabaseError;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How long a request waits for a pooled connection before it answers 503.
pub const ACQUIRE_TIMEOUT: Duration = Duration::from_secs(2);
/// Retry-After of a 503 `storage-unavailable` [s].
pub const RETRY_AFTER_S: u64 = 2;

/// What kind of unavailability an error is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unavailable {
    /// The disk (or the database's quota) is full.
    DiskFull,
    /// The file system or the database is read-only.
    ReadOnly,
    /// The file system failed an I/O operation or the file cannot be opened.
    Io,
    /// The database server cannot be reached, refused, or dropped the connection.
    Connection,
    /// No connection became free within [`ACQUIRE_TIMEOUT`], or the database did not answer
    /// in time.
    Timeout,
    /// The database is locked by another writer for longer than the busy timeout.
    Busy,
}

impl Unavailable {
    /// Label of the metrics and word of the problem detail.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::DiskFull => "disk-full",
            Self::ReadOnly => "read-only",
            Self::Io => "io-error",
            Self::Connection => "connection",
            Self::Timeout => "timeout",
            Self::Busy => "busy",
        }
    }

    /// The problem detail clients get.
    pub fn detail(self) -> &'static str {
        match self {
            Self::DiskFull => "the storage is full",
            Self::ReadOnly => "the storage is read-only",
            Self::Io => "the storage fails to read or write",
            Self::Connection => "the database cannot be reached",
            Self::Timeout => "the database does not answer in time",
            Self::Busy => "the database is locked by another writer",
        }
    }
}

impl StoreError {
    /// The kind of unavailability this error is, or `None` for any other error.
    pub fn unavailable(&self) -> Option<Unavailable> {
        let StoreError::Database(e) = self else {
            return None;
        };
        match e {
            sqlx::Error::PoolTimedOut => Some(Unavailable::Timeout),
            sqlx::Error::PoolClosed
            | sqlx::Error::Io(_)
            | sqlx::Error::Tls(_)
            | sqlx::Error::Protocol(_)
            | sqlx::Error::WorkerCrashed => Some(Unavailable::Connection),
            sqlx::Error::Database(db) => database_unavailable(db.as_ref()),
            _ => None,
        }
    }
}

/// SQLite result codes (primary code: the low byte) and PostgreSQL SQLSTATE classes.
fn database_unavailable(db: &dyn DatabaseError) -> Option<Unavailable> {
    let code = db.code()?;
    if db
        .try_downcast_ref::<sqlx::postgres::PgDatabaseError>()
        .is_some()
    {
        return match code.as_ref() {
            "53100" => Some(Unavailable::DiskFull),
            "25006" => Some(Unavailable::ReadOnly),
            "58030" => Some(Unavailable::Io),
            c if c.starts_with("08") || c.starts_with("57P") || c.starts_with("53") => {
                Some(Unavailable::Connection)
            }
            "57014" => Some(Unavailable::Timeout),
            _ => None,
        };
    }
    match code.parse::<i32>().ok()? & 0xff {
        13 => Some(Unavailable::DiskFull), // SQLITE_FULL
        8 => Some(Unavailable::ReadOnly),  // SQLITE_READONLY
        10 | 14 => Some(Unavailable::Io),  // SQLITE_IOERR, SQLITE_CANTOPEN
        5 | 6 => Some(Unavailable::Busy),  // SQLITE_BUSY, SQLITE_LOCKED
        _ => None,
    }
}

/// The storage's state as the service last saw it; cheap to share.
#[derive(Debug, Default)]
pub struct StorageHealth {
    failing: Mutex<Option<(Instant, Unavailable)>>,
}

impl StorageHealth {
    /// A use of the storage failed with `kind`.
    pub fn failed(&self, kind: Unavailable) {
        metrics::counter!("mmplan_storage_unavailable_total", "cause" => kind.as_str())
            .increment(1);
        metrics::gauge!("mmplan_storage_available").set(0.0);
        let mut failing = self.failing.lock().expect("storage health");
        if failing.is_none() {
            tracing::warn!(cause = kind.as_str(), "storage unavailable");
        }
        *failing = Some((Instant::now(), kind));
    }

    /// A write committed: the storage is available.
    pub fn recovered(&self) {
        metrics::gauge!("mmplan_storage_available").set(1.0);
        let mut failing = self.failing.lock().expect("storage health");
        if let Some((since, kind)) = failing.take() {
            tracing::info!(
                cause = kind.as_str(),
                after_s = since.elapsed().as_secs_f64(),
                "storage available again"
            );
        }
    }

    /// The last failure, while no write has committed since.
    pub fn failing(&self) -> Option<Unavailable> {
        self.failing.lock().expect("storage health").map(|(_, k)| k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
    use std::str::FromStr;

    /// A real SQLite error from `sql` on a fresh database in `dir` opened with `options`.
    async fn sqlite_error(options: SqliteConnectOptions, setup: &[&str], sql: &str) -> StoreError {
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .unwrap();
        for s in setup {
            sqlx::query(sqlx::AssertSqlSafe(s.to_string()))
                .execute(&pool)
                .await
                .unwrap();
        }
        let e = sqlx::query(sqlx::AssertSqlSafe(sql.to_string()))
            .execute(&pool)
            .await
            .unwrap_err();
        StoreError::Database(e)
    }

    #[tokio::test]
    async fn sqlite_full_and_read_only_databases_are_unavailable_storage() {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("t.db").display());
        let rw = SqliteConnectOptions::from_str(&url)
            .unwrap()
            .create_if_missing(true);
        // A database that may not grow past its current pages is full.
        let full = sqlite_error(
            rw.clone(),
            &["CREATE TABLE t (x BLOB)", "PRAGMA max_page_count = 2"],
            "INSERT INTO t VALUES (zeroblob(100000))",
        )
        .await;
        assert_eq!(full.unavailable(), Some(Unavailable::DiskFull), "{full}");
        let read_only = sqlite_error(rw.read_only(true), &[], "INSERT INTO t VALUES (1)").await;
        assert_eq!(
            read_only.unavailable(),
            Some(Unavailable::ReadOnly),
            "{read_only}"
        );
        let syntax = sqlite_error(
            SqliteConnectOptions::from_str(&url).unwrap(),
            &[],
            "SELEC 1",
        )
        .await;
        assert_eq!(syntax.unavailable(), None, "{syntax}");
        assert_eq!(
            StoreError::Database(sqlx::Error::PoolTimedOut).unavailable(),
            Some(Unavailable::Timeout)
        );
        assert_eq!(StoreError::Invalid("x".into()).unavailable(), None);
    }
}
