//! The two database backends and the macros that run one piece of query code on either:
//! [`on_writer!`] binds the pool writes go through (SQLite's single writer, PostgreSQL's pool)
//! and [`on_reader!`] the pool reads go through; the body is compiled once per backend, so the
//! same `sqlx::query(..)` text serves both. [`BeginWrite::begin_write`] opens a write
//! transaction the backend's way (`BEGIN IMMEDIATE` on SQLite).

use super::group_commit::GroupCommit;
use super::health::ACQUIRE_TIMEOUT;
use crate::store::error::{StoreError, StoreResult};
use std::time::Duration;

/// How long a connection waits for the write lock before SQLITE_BUSY.
pub const BUSY_TIMEOUT: Duration = Duration::from_secs(5);

/// WAL pages after which a commit checkpoints (SQLite's default is 1000, 4 MB). The commit
/// that crosses the mark copies the WAL into the database file and syncs it while holding the
/// single writer, so submissions queue behind it: smaller, more frequent checkpoints bound that
/// stall. The load benchmark (`cargo bench --bench load`), POST p99 at 200 req/s while jobs
/// finish: 8.3 ms at 1000 pages, 17.9 ms at 4000, 6.5 ms at 250, 6.7 ms at 100
/// (docs/performance.md).
const WAL_AUTOCHECKPOINT_PAGES: u32 = 256;
use sqlx::postgres::{PgConnectOptions, PgPool, PgPoolOptions};
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::str::FromStr;

/// The SQL dialect of a backend, for the few statements that differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    Sqlite,
    Postgres,
}

impl Dialect {
    /// Row lock clause for a read that precedes an update in the same transaction (SQLite
    /// already holds the database write lock from `BEGIN IMMEDIATE`).
    pub fn for_update(self) -> &'static str {
        match self {
            Dialect::Sqlite => "",
            Dialect::Postgres => " FOR UPDATE",
        }
    }
    /// Row lock clause of the claim: PostgreSQL replicas skip rows another replica is claiming.
    pub fn skip_locked(self) -> &'static str {
        match self {
            Dialect::Sqlite => "",
            Dialect::Postgres => " FOR UPDATE SKIP LOCKED",
        }
    }
}

#[derive(Clone, Debug)]
pub(in crate::store) enum Backend {
    Sqlite {
        writer: SqlitePool,
        readers: SqlitePool,
        group: GroupCommit,
    },
    Postgres {
        pool: PgPool,
    },
}

/// Run `$body` with `$db` bound to the write pool and `$dialect` to the backend's [`Dialect`].
macro_rules! on_writer {
    ($store:expr, |$db:ident, $dialect:ident| $body:expr) => {
        match &$store.backend {
            $crate::store::connection::backend::Backend::Sqlite { writer: $db, .. } => {
                #[allow(unused_variables)]
                let $dialect = $crate::store::Dialect::Sqlite;
                $body
            }
            $crate::store::connection::backend::Backend::Postgres { pool: $db } => {
                #[allow(unused_variables)]
                let $dialect = $crate::store::Dialect::Postgres;
                $body
            }
        }
    };
}

/// Run `$body` with `$db` bound to the read pool.
macro_rules! on_reader {
    ($store:expr, |$db:ident| $body:expr) => {
        match &$store.backend {
            $crate::store::connection::backend::Backend::Sqlite { readers: $db, .. } => $body,
            $crate::store::connection::backend::Backend::Postgres { pool: $db } => $body,
        }
    };
}

impl Backend {
    pub(in crate::store) async fn open(url: &str, connections: u32) -> StoreResult<Self> {
        if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            let options = PgConnectOptions::from_str(url)?.application_name("mmplan");
            let pool = PgPoolOptions::new()
                .max_connections(connections.max(1) + 2)
                .min_connections(1)
                .acquire_timeout(ACQUIRE_TIMEOUT)
                .connect_with(options)
                .await?;
            // The migrator holds an advisory lock: replicas starting together migrate once.
            sqlx::migrate!("./migrations/postgres").run(&pool).await?;
            return Ok(Backend::Postgres { pool });
        }
        if !url.starts_with("sqlite:") {
            return Err(StoreError::Invalid(
                "database_url: must start with sqlite:, postgres:// or postgresql://".into(),
            ));
        }
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(BUSY_TIMEOUT)
            .foreign_keys(true)
            .pragma("wal_autocheckpoint", WAL_AUTOCHECKPOINT_PAGES.to_string());
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .acquire_timeout(ACQUIRE_TIMEOUT)
            .connect_with(options.clone())
            .await?;
        sqlx::migrate!("./migrations/sqlite").run(&writer).await?;
        let readers = SqlitePoolOptions::new()
            .max_connections(connections.max(1))
            .acquire_timeout(ACQUIRE_TIMEOUT)
            .connect_with(options.read_only(true))
            .await?;
        let group = GroupCommit::start(writer.clone());
        Ok(Backend::Sqlite {
            writer,
            readers,
            group,
        })
    }

    /// The group-commit task of submissions (SQLite only).
    pub(in crate::store) fn group_commit(&self) -> Option<&GroupCommit> {
        match self {
            Backend::Sqlite { group, .. } => Some(group),
            Backend::Postgres { .. } => None,
        }
    }

    pub(in crate::store) fn dialect(&self) -> Dialect {
        match self {
            Backend::Sqlite { .. } => Dialect::Sqlite,
            Backend::Postgres { .. } => Dialect::Postgres,
        }
    }

    pub(in crate::store) async fn close(&self) {
        match self {
            Backend::Sqlite {
                writer, readers, ..
            } => {
                writer.close().await;
                readers.close().await;
            }
            Backend::Postgres { pool } => pool.close().await,
        }
    }

    pub(in crate::store) async fn pragma(&self, name: &str) -> StoreResult<String> {
        let allowed = [
            "journal_mode",
            "synchronous",
            "foreign_keys",
            "busy_timeout",
        ];
        let Backend::Sqlite { writer, .. } = self else {
            return Err(StoreError::Invalid(format!(
                "pragma {name}: PostgreSQL has no pragmas"
            )));
        };
        if !allowed.contains(&name) {
            return Err(StoreError::Invalid(format!(
                "pragma {name} is not readable here"
            )));
        }
        use sqlx::Row;
        let sql = sqlx::AssertSqlSafe(format!("PRAGMA {name}"));
        let row = sqlx::query(sql).fetch_one(writer).await?;
        if let Ok(text) = row.try_get::<String, _>(0) {
            return Ok(text);
        }
        Ok(row.try_get::<i64, _>(0)?.to_string())
    }
}
