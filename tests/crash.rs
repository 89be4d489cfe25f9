//! A real service process (the demo server: `mmplan serve`'s service with the demo engine):
//! SIGKILL mid-run, restart, and every job finishes exactly once; SIGTERM drains and exits
//! well within 25 s; drains, more of them than `--max-attempts`, do not use up a job's
//! attempts. Also the demo engine itself.

use crate::common;

use common::demo_engine::DemoEngine;
use common::process::{ServerProcess, get_json, job_state as state_of};
use common::test_db::TestDatabase;
use mmplan::runner::engine::{EngineRejection, PlanContext, PlanEngine, ServiceLimits};
use serde_json::{Value, json};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn start(db: &Path) -> ServerProcess {
    ServerProcess::start(&format!("sqlite://{}", db.display()), &[])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn after_a_sigkill_mid_run_a_restart_finishes_every_job_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("crash.db");
    let client = reqwest::Client::new();
    let mut server = start(&db);
    let mut ids = Vec::new();
    for i in 0..5 {
        let body = json!({ "tasks": [{ "x_m": i as f64, "y_m": 1.0 }], "iterations": 8, "iteration_ms": 100 });
        let r = client
            .post(format!("{}/v1/jobs", server.base))
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 202);
        ids.push(
            r.json::<Value>().await.unwrap()["id"]
                .as_str()
                .unwrap()
                .to_owned(),
        );
    }
    let started = Instant::now();
    while state_of(&client, &server.base, &ids[0]).await["state"] != "running" {
        assert!(started.elapsed() < Duration::from_secs(20));
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    server.child.kill().unwrap(); // SIGKILL
    server.child.wait().unwrap();

    let mut server = start(&db);
    let started = Instant::now();
    for id in &ids {
        loop {
            let job = state_of(&client, &server.base, id).await;
            if job["state"] == "succeeded" {
                break;
            }
            assert_ne!(job["state"], "failed", "{job}");
            assert!(started.elapsed() < Duration::from_secs(60), "{job}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    let first = state_of(&client, &server.base, &ids[0]).await;
    assert_eq!(
        first["attempts"], 2,
        "the interrupted job ran again: {first}"
    );
    let energy = get_json(&client, &format!("{}/v1/metrics/energy", server.base)).await;
    assert_eq!(energy["jobs"], 5, "one result per job: {energy}");
    server.child.kill().unwrap();
    server.child.wait().unwrap();

    let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
        .await
        .unwrap();
    for table in ["plan_records", "energy_metrics"] {
        let n: i64 =
            sqlx::query_scalar(sqlx::AssertSqlSafe(format!("SELECT count(*) FROM {table}")))
                .fetch_one(&pool)
                .await
                .unwrap();
        assert_eq!(n, 5, "{table}");
    }
    let running: i64 = sqlx::query_scalar("SELECT count(*) FROM jobs WHERE state <> 'succeeded'")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(running, 0);
    let view: i64 = sqlx::query_scalar("SELECT count(*) FROM energy_dashboard")
        .fetch_one(&pool)
        .await
        .unwrap();
    assert_eq!(view, 5);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_requeues_a_long_job_and_exits_well_within_25_seconds() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("term.db");
    let client = reqwest::Client::new();
    let mut server = start(&db);
    let body =
        json!({ "tasks": [{ "x_m": 1.0, "y_m": 1.0 }], "iterations": 1000, "iteration_ms": 50 });
    let r = client
        .post(format!("{}/v1/jobs", server.base))
        .json(&body)
        .send()
        .await
        .unwrap();
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned();
    while state_of(&client, &server.base, &id).await["state"] != "running" {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let sent = Instant::now();
    let status = Command::new("kill")
        .args(["-TERM", &server.child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let exit = server.child.wait().unwrap();
    assert!(exit.success(), "{exit:?}");
    assert!(
        sent.elapsed() < Duration::from_secs(25),
        "{:?}",
        sent.elapsed()
    );
    let log: Vec<String> = server.log.try_iter().collect();
    assert!(log.iter().any(|l| l.contains("shutting down")), "{log:?}");

    let mut server = start(&db);
    let job = state_of(&client, &server.base, &id).await;
    assert!(
        job["state"] == "queued" || job["state"] == "running",
        "{job}"
    );
    assert_eq!(job["failure_reason"], Value::Null);
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

/// Wait until the job runs its `attempt`-th claim, then a little into it.
async fn running_attempt(client: &reqwest::Client, server: &ServerProcess, id: &str, attempt: u64) {
    let started = Instant::now();
    loop {
        let job = state_of(client, &server.base, id).await;
        assert_eq!(job["failure_reason"], Value::Null, "{job}");
        if job["state"] == "running" && job["attempts"] == attempt {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "attempt {attempt} never ran: {job}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
}

/// One long job, SIGTERMed mid-run and restarted `DRAINS` times (more than `--max-attempts`),
/// then SIGKILLed once: the job still succeeds, since only the killed run is an attempt that
/// did not finish.
async fn drains_do_not_use_up_attempts(database_url: &str, extra: &[&str]) {
    const DRAINS: u64 = 4;
    let mut args = vec!["--max-attempts", "2", "--drain-seconds", "0.2"];
    args.extend(extra);
    let client = reqwest::Client::new();
    let mut server = ServerProcess::start(database_url, &args);
    // 40 × 100 ms: longer than each interrupted run.
    let body =
        json!({ "tasks": [{ "x_m": 1.0, "y_m": 1.0 }], "iterations": 40, "iteration_ms": 100 });
    let r = client
        .post(format!("{}/v1/jobs", server.base))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned();
    for attempt in 1..=DRAINS {
        running_attempt(&client, &server, &id, attempt).await;
        server.signal("TERM");
        let exit = server.child.wait().unwrap();
        assert!(exit.success(), "drain {attempt}: {exit:?}");
        server = ServerProcess::start(database_url, &args);
        let job = state_of(&client, &server.base, &id).await;
        assert!(
            job["state"] == "queued" || job["state"] == "running",
            "drain {attempt}: {job}"
        );
    }
    running_attempt(&client, &server, &id, DRAINS + 1).await;
    server.kill(); // SIGKILL
    let mut server = ServerProcess::start(database_url, &args);
    let started = Instant::now();
    let job = loop {
        let job = state_of(&client, &server.base, &id).await;
        if job["state"] == "succeeded" || job["state"] == "failed" {
            break job;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "{job}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(job["state"], "succeeded", "{job}");
    assert_eq!(job["attempts"], DRAINS + 2, "every claim is counted: {job}");
    server.kill();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_sqlite_drains_beyond_max_attempts_then_a_crash_still_let_the_job_succeed() {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("drains.db").display());
    drains_do_not_use_up_attempts(&url, &[]).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn on_postgres_drains_beyond_max_attempts_then_a_crash_still_let_the_job_succeed() {
    let db = TestDatabase::postgres().await;
    // A replica does not take over running jobs at start-up: the killed run is rescued when
    // its lease expires, so the lease is short.
    drains_do_not_use_up_attempts(db.url(), &["--lease-seconds", "1"]).await;
}

fn demo_engine() -> DemoEngine {
    DemoEngine::new(ServiceLimits {
        max_tasks: 3,
        time_budget: Duration::from_secs(5),
    })
}

#[test]
fn a_demo_job_plans_to_a_valid_trajectory_through_its_tasks() {
    let job = demo_engine()
        .validate(br#"{"tasks":[{"x_m":3,"y_m":4}],"seed":9}"#)
        .unwrap();
    assert_eq!(job.seed, 9);
    let out = demo_engine()
        .plan(&job, &PlanContext::detached(Duration::from_secs(5)))
        .unwrap();
    let last = out.result.plan.samples.last().unwrap();
    assert_eq!(last.platform, nalgebra::Vector3::new(3.0, 4.0, 0.0));
    assert!((last.t_s - 5.0).abs() < 1e-12);
    assert!(out.encode().is_ok(), "every number finite");
}

#[test]
fn bad_demo_documents_are_rejected_by_field() {
    let e = demo_engine();
    assert!(matches!(
        e.validate(b"{"),
        Err(EngineRejection::Malformed(_))
    ));
    let Err(EngineRejection::Invalid(errs)) = e.validate(br#"{"tasks":[]}"#) else {
        panic!("expected invalid")
    };
    assert_eq!(errs.0[0].field, "tasks");
    let many =
        br#"{"tasks":[{"x_m":1,"y_m":1},{"x_m":1,"y_m":1},{"x_m":1,"y_m":1},{"x_m":1,"y_m":1}]}"#;
    assert!(matches!(e.validate(many), Err(EngineRejection::Invalid(_))));
}
