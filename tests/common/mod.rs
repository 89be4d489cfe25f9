//! Test harness: `spawn_app` runs the service with the [`engine::TestEngine`] on a loopback
//! port and its own database: a SQLite file in a temporary directory, or — when
//! `MMPLAN_TEST_DATABASE=postgres` (as `.ci/test` sets for a second run of the API tests) — a
//! fresh database on the test PostgreSQL server.
#![allow(dead_code)]

pub mod auth;
#[path = "../support/demo_engine.rs"]
pub mod demo_engine;
pub mod engine;
pub mod process;
pub mod schema;
#[path = "../support/test_db.rs"]
pub mod test_db;

use mmplan::app::{Application, ShutdownHandle};
use mmplan::config::ServeArgs;
use mmplan::runner::worker::Worker;
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub struct TestApp {
    pub address: String,
    pub client: reqwest::Client,
    pub worker: Arc<Worker>,
    pub database_url: String,
    pub shutdown: ShutdownHandle,
    pub server: tokio::task::JoinHandle<anyhow::Result<()>>,
    _db: test_db::TestDatabase,
}

/// The service with one automatic worker.
pub async fn spawn_app() -> TestApp {
    spawn_app_with(|_| {}).await
}

/// The service with no automatic worker: the test runs `app.worker.process_next_job()`.
pub async fn spawn_manual_app() -> TestApp {
    spawn_app_with(|c| c.concurrent_jobs = Some(0)).await
}

pub async fn spawn_app_with(configure: impl FnOnce(&mut ServeArgs)) -> TestApp {
    spawn_app_with_engine(|_| Arc::new(engine::TestEngine), configure).await
}

/// The service with the real planning engine (benchmark planner and optimizer).
pub async fn spawn_planner_app(configure: impl FnOnce(&mut ServeArgs)) -> TestApp {
    let engine = |c: &ServeArgs| -> Arc<dyn mmplan::runner::engine::PlanEngine> {
        Arc::new(
            mmplan::runner::planner_engine::PlannerEngine::new(c.job_limits())
                .with_reach_maps(crate::shared_maps::maps().clone()),
        )
    };
    spawn_app_with_engine(engine, |c| {
        c.worker_threads = 2;
        c.max_body_bytes = 1024 * 1024;
        configure(c)
    })
    .await
}

pub async fn spawn_app_with_engine(
    make_engine: impl FnOnce(&ServeArgs) -> Arc<dyn mmplan::runner::engine::PlanEngine>,
    configure: impl FnOnce(&mut ServeArgs),
) -> TestApp {
    let db = test_database().await;
    let database_url = db.url().to_string();
    let mut config = ServeArgs::with("127.0.0.1:0".parse().unwrap(), database_url.clone());
    config.worker_threads = 1;
    config.concurrent_jobs = Some(1);
    config.max_body_bytes = 64 * 1024;
    config.drain_s = 2.0;
    // Tests poll faster than the default per-client rate limit; rate-limit tests set one.
    config.rate_limit_per_minute = 0;
    configure(&mut config);
    let engine = make_engine(&config);
    let app = Application::build(config, engine).await.unwrap();
    let address = format!("http://{}", app.address());
    let worker = app.worker();
    let shutdown = app.shutdown_handle();
    let server = tokio::spawn(app.run_until_stopped());
    TestApp {
        address,
        client: reqwest::Client::new(),
        worker,
        database_url,
        shutdown,
        server,
        _db: db,
    }
}

/// The database of one test app: SQLite unless `MMPLAN_TEST_DATABASE=postgres`.
pub async fn test_database() -> test_db::TestDatabase {
    use test_db::TestDatabase;
    match std::env::var("MMPLAN_TEST_DATABASE").as_deref() {
        Ok("postgres") => TestDatabase::postgres().await,
        Ok("sqlite") | Err(_) => TestDatabase::sqlite(),
        Ok(other) => panic!("MMPLAN_TEST_DATABASE={other}: expected sqlite or postgres"),
    }
}

/// A valid test job through `tasks`.
pub fn job(tasks: &[[f64; 2]]) -> Value {
    json!({ "tasks": tasks, "seed": 7, "iterations": 2 })
}

impl TestApp {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.address)
    }

    pub async fn submit(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(self.url("/v1/jobs"))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    /// Submit and return the new job's id.
    pub async fn submit_ok(&self, body: &Value) -> String {
        let r = self.submit(body).await;
        assert_eq!(r.status(), 202, "{:?}", r.text().await);
        r.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string()
    }

    pub async fn get_json(&self, path: &str) -> Value {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "GET {path}");
        r.json().await.unwrap()
    }

    /// Poll the job until it is in a terminal state (panics after `timeout`).
    pub async fn wait_for_end(&self, id: &str, timeout: Duration) -> Value {
        let started = Instant::now();
        loop {
            let job = self.get_json(&format!("/v1/jobs/{id}")).await;
            if ["succeeded", "failed", "cancelled"].contains(&job["state"].as_str().unwrap()) {
                return job;
            }
            assert!(started.elapsed() < timeout, "job {id} did not end: {job}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Poll until the job is running.
    pub async fn wait_for_running(&self, id: &str) {
        let started = Instant::now();
        while self.get_json(&format!("/v1/jobs/{id}")).await["state"] != "running" {
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "job {id} never ran"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    pub async fn job_count(&self) -> usize {
        self.get_json("/v1/jobs?limit=100").await["jobs"]
            .as_array()
            .unwrap()
            .len()
    }
}

impl TestApp {
    pub async fn get_text(&self, path: &str) -> String {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "GET {path}");
        r.text().await.unwrap()
    }
}

/// A realistic limit set of the built-in robot: joint velocities 2, 2, 2, 3, 3, 3 rad/s; joint
/// torques 10, 30, 12, 3, 3, 2 N·m (about twice the largest holding torque over the joint
/// ranges); platform 1 m/s, 1 m/s², 1 rad/s, 2 rad/s².
pub fn realistic_limits() -> Value {
    json!({
        "platform_speed_m_s": 1.0,
        "platform_acceleration_m_s2": 1.0,
        "platform_yaw_rate_rad_s": 1.0,
        "platform_yaw_acceleration_rad_s2": 2.0,
        "joint_velocity_rad_s": [2.0, 2.0, 2.0, 3.0, 3.0, 3.0],
        "joint_torque_n_m": [10.0, 30.0, 12.0, 3.0, 3.0, 2.0]
    })
}

/// [`realistic_limits`] with jerk limits: joints 20, 20, 20, 40, 40, 40 rad/s³, the
/// platform 5 m/s³.
pub fn realistic_jerk_limits() -> Value {
    let mut limits = realistic_limits();
    limits["joint_jerk_rad_s3"] = json!([20.0, 20.0, 20.0, 40.0, 40.0, 40.0]);
    limits["platform_jerk_m_s3"] = json!(5.0);
    limits
}

/// `doc` with the built-in robot stating [`realistic_limits`].
pub fn with_realistic_limits(mut doc: Value) -> Value {
    doc["robot"] = serde_json::to_value(mmplan::robot::RobotSpec::vincitech()).unwrap();
    doc["robot"]["limits"] = realistic_limits();
    doc
}
