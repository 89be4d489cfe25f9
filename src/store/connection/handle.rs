//! The handle on the database: opening it (migrations, conversion of results stored in an
//! earlier format), its backend and the storage's health.

use super::backend::{Backend, Dialect};
use super::health::StorageHealth;
use crate::store::begin_write::BeginWrite;
use crate::store::error::StoreResult;

/// Handle on the database; cheap to clone.
#[derive(Clone, Debug)]
pub struct Store {
    pub(in crate::store) backend: Backend,
    health: std::sync::Arc<StorageHealth>,
}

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

    /// The storage's state shared by every clone of this store.
    pub fn health(&self) -> &StorageHealth {
        &self.health
    }

    /// Commit a write that changes nothing the service reads: proves that the storage takes
    /// writes again (SQLite: the `user_version` of the file header; PostgreSQL: a transaction
    /// with an id, whose commit is logged).
    pub async fn probe_write(&self) -> StoreResult<()> {
        on_writer!(self, |db, dialect| {
            let mut tx = db.begin_write().await?;
            match dialect {
                Dialect::Sqlite => {
                    let version: i64 = sqlx::query_scalar("PRAGMA user_version")
                        .fetch_one(&mut *tx)
                        .await?;
                    let next = (version + 1) % i64::from(i32::MAX);
                    sqlx::query(sqlx::AssertSqlSafe(format!("PRAGMA user_version = {next}")))
                        .execute(&mut *tx)
                        .await?;
                }
                Dialect::Postgres => {
                    sqlx::query("SELECT txid_current()")
                        .execute(&mut *tx)
                        .await?;
                }
            }
            tx.commit().await?;
        });
        Ok(())
    }
}
