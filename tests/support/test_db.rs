//! Throw-away databases for tests: a fresh SQLite file in a temporary directory, or a fresh
//! database on the PostgreSQL server named by `MMPLAN_TEST_POSTGRES_URL` (default
//! the server `.ci/services` starts), dropped again when the guard goes out of scope.
//! Test code only: the store's unit tests (`src/store/operations/queue_tests.rs`) and the integration
//! tests include this file with `#[path]`; it uses no item of the crate, so it compiles in
//! both.
#![allow(dead_code)]

use sqlx::Connection;
use sqlx::postgres::PgConnection;

/// URL of the PostgreSQL maintenance database the tests create their databases from:
/// `MMPLAN_TEST_POSTGRES_URL`, else the `postgres` database on 127.0.0.1:5432 as the current
/// user (trust authentication, as on these machines).
pub fn admin_url() -> String {
    std::env::var("MMPLAN_TEST_POSTGRES_URL").unwrap_or_else(|_| {
        let user = std::env::var("USER").unwrap_or_else(|_| "root".to_string());
        format!("postgres://{user}@127.0.0.1:5432/postgres")
    })
}

/// A test database; dropping it deletes the file or drops the PostgreSQL database.
pub enum TestDatabase {
    Sqlite {
        url: String,
        _dir: tempfile::TempDir,
    },
    Postgres {
        url: String,
        name: String,
    },
}

impl TestDatabase {
    /// A new SQLite file.
    pub fn sqlite() -> Self {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let url = format!("sqlite://{}", dir.path().join("test.db").display());
        TestDatabase::Sqlite { url, _dir: dir }
    }

    /// A new, empty PostgreSQL database. Panics with a hint when the server is not reachable:
    /// these tests need a real server (`.ci/run` starts the machine's PostgreSQL).
    pub async fn postgres() -> Self {
        let admin = admin_url();
        let mut conn = PgConnection::connect(&admin).await.unwrap_or_else(|e| {
            panic!(
                "PostgreSQL at {admin} is needed for this test ({e}); start it with \
                 `pg_ctlcluster --skip-systemctl-redirect $(ls /etc/postgresql) main start` or \
                 set MMPLAN_TEST_POSTGRES_URL"
            )
        });
        let name = format!("mmplan_test_{}", uuid::Uuid::new_v4().simple());
        sqlx::query(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&mut conn)
            .await
            .expect("creating a test database");
        let _ = conn.close().await;
        let base = admin
            .rsplit_once('/')
            .map(|(base, _)| base)
            .unwrap_or(&admin);
        TestDatabase::Postgres {
            url: format!("{base}/{name}"),
            name,
        }
    }

    pub fn url(&self) -> &str {
        match self {
            TestDatabase::Sqlite { url, .. } | TestDatabase::Postgres { url, .. } => url,
        }
    }
}

impl Drop for TestDatabase {
    fn drop(&mut self) {
        let TestDatabase::Postgres { name, .. } = self else {
            return;
        };
        admin_execute_blocking(format!("DROP DATABASE IF EXISTS {name} WITH (FORCE)"));
    }
}

/// Run `sql` on the maintenance database and wait, from any context (also inside a runtime,
/// as `Drop` implementations are): a thread with a runtime of its own. Errors are ignored;
/// used to clean up after tests.
pub fn admin_execute_blocking(sql: String) {
    let _ = std::thread::spawn(move || {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("a runtime");
        rt.block_on(async {
            if let Ok(mut conn) = PgConnection::connect(&admin_url()).await {
                let _ = sqlx::query(sqlx::AssertSqlSafe(sql))
                    .execute(&mut conn)
                    .await;
            }
        });
    })
    .join();
}
