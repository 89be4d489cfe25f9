//! Fresh PostgreSQL databases for the deploy files' `postgres://` URLs, set up the way
//! docs/deploy.md asks of a server: an existing database owned by a role that is neither a
//! superuser nor may create databases or roles. On the local server of
//! `tests/support/test_db.rs` (127.0.0.1:5432 unless `MMPLAN_TEST_POSTGRES_URL` says otherwise).

use super::support::root;
use super::test_db::{TestDatabase, admin_execute_blocking, admin_url};
use sqlx::Connection;
use sqlx::postgres::PgConnection;

/// A fresh database and the role that owns it; dropped in that order (fields drop in
/// declaration order), so the role owns nothing any more when it is dropped.
pub struct DeployDatabase {
    _database: TestDatabase,
    _role: Role,
    /// The deploy file's URL with the user, host, port and database replaced.
    pub url: String,
    pub role: String,
}

struct Role(String);

impl Drop for Role {
    fn drop(&mut self) {
        admin_execute_blocking(format!("DROP ROLE IF EXISTS {}", self.0));
    }
}

async fn admin_execute(conn: &mut PgConnection, sql: String) -> Result<(), sqlx::Error> {
    sqlx::query(sqlx::AssertSqlSafe(sql))
        .execute(conn)
        .await
        .map(|_| ())
}

/// The parts of `postgres://user:password@host:port/database?query` that are swapped or kept.
struct PgUrl<'a> {
    scheme: &'a str,
    password: Option<&'a str>,
    host_port: &'a str,
    database: &'a str,
    query: Option<&'a str>,
}

fn parse(url: &str) -> PgUrl<'_> {
    let (scheme, rest) = url
        .split_once("://")
        .unwrap_or_else(|| panic!("{url}: no scheme"));
    let (rest, query) = match rest.split_once('?') {
        Some((rest, query)) => (rest, Some(query)),
        None => (rest, None),
    };
    let (authority, database) = rest
        .split_once('/')
        .unwrap_or_else(|| panic!("{url}: no database"));
    let (userinfo, host_port) = match authority.rsplit_once('@') {
        Some((userinfo, host_port)) => (Some(userinfo), host_port),
        None => (None, authority),
    };
    let password = userinfo.and_then(|u| u.split_once(':')).map(|(_, p)| p);
    PgUrl {
        scheme,
        password,
        host_port,
        database,
        query,
    }
}

/// A fresh database for the deploy file's `file_url`: a new role (with the file's password, if
/// any) owns it; the URL keeps the file's scheme, password and query (`sslmode`, …) and gets
/// the role, the test server's host and port and the new database.
pub async fn deploy_database(file_url: &str) -> DeployDatabase {
    let database = TestDatabase::postgres().await;
    let name = match &database {
        TestDatabase::Postgres { name, .. } => name.clone(),
        TestDatabase::Sqlite { .. } => unreachable!("asked for PostgreSQL"),
    };
    let file = parse(file_url);
    let server = parse(database.url());
    let role = format!("mmplan_deploy_{}", uuid::Uuid::new_v4().simple());
    let mut admin = PgConnection::connect(&admin_url()).await.unwrap();
    let password = match file.password {
        Some(p) => format!(" PASSWORD '{}'", p.replace('\'', "''")),
        None => String::new(),
    };
    admin_execute(
        &mut admin,
        format!("CREATE ROLE {role} LOGIN NOSUPERUSER NOCREATEDB NOCREATEROLE{password}"),
    )
    .await
    .expect("creating the deploy role");
    let guard = Role(role.clone());
    admin_execute(&mut admin, format!("ALTER DATABASE {name} OWNER TO {role}"))
        .await
        .expect("handing the database to the deploy role");
    let _ = admin.close().await;
    let userinfo = match file.password {
        Some(p) => format!("{role}:{p}"),
        None => role.clone(),
    };
    let mut url = format!(
        "{}://{userinfo}@{}/{}",
        file.scheme, server.host_port, server.database
    );
    if let Some(query) = file.query {
        url.push('?');
        url.push_str(query);
    }
    assert_ne!(file.database, "", "{file_url}: no database name");
    DeployDatabase {
        _database: database,
        _role: guard,
        url,
        role,
    }
}

/// The migration versions `_sqlx_migrations` records as applied, and the owner of `jobs`.
pub async fn migrated(url: &str) -> (Vec<i64>, String) {
    let mut conn = PgConnection::connect(url).await.unwrap();
    let versions: Vec<(i64,)> =
        sqlx::query_as("SELECT version FROM _sqlx_migrations WHERE success ORDER BY version")
            .fetch_all(&mut conn)
            .await
            .expect("_sqlx_migrations exists");
    let (owner,): (String,) =
        sqlx::query_as("SELECT tableowner::text FROM pg_tables WHERE tablename = 'jobs'")
            .fetch_one(&mut conn)
            .await
            .expect("the jobs table exists");
    let _ = conn.close().await;
    (versions.into_iter().map(|(v,)| v).collect(), owner)
}

/// The versions of `migrations/postgres` (the number before `_` of each `.sql` file).
pub fn postgres_migration_versions() -> Vec<i64> {
    let mut versions: Vec<i64> = std::fs::read_dir(root().join("migrations/postgres"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".sql"))
        .map(|f| f.split('_').next().unwrap().parse().unwrap())
        .collect();
    versions.sort();
    assert!(!versions.is_empty(), "no PostgreSQL migrations");
    versions
}

pub fn is_postgres(url: &str) -> bool {
    url.starts_with("postgres://") || url.starts_with("postgresql://")
}
