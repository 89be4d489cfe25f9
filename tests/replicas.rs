//! Several replicas of a real service process sharing one PostgreSQL database (a fresh one per
//! test on the server `.ci/services` starts): the demo server, whose jobs sleep
//! `iterations × iteration_ms`. Jobs submitted to any replica are claimed by whichever is free
//! (`FOR UPDATE SKIP LOCKED`); a replica killed mid-job has that job rescued when its lease
//! expires, and a replica that lost its lease (paused past it) cannot write a result.

use crate::common;

use common::process::{ServerProcess, get_json, job_state};
use common::test_db::TestDatabase;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Short leases so rescues happen within seconds: the lease is 2 s, heartbeats every
/// 2/3 s, the reaper runs every 2 s.
const REPLICA_ARGS: [&str; 6] = [
    "--lease-seconds",
    "2",
    "--concurrent-jobs",
    "1",
    "--worker-threads",
    "1",
];

async fn submit(client: &reqwest::Client, base: &str, i: usize, iterations: u32) -> String {
    let body = json!({
        "tasks": [{ "x_m": i as f64, "y_m": 1.0 }],
        "iterations": iterations,
        "iteration_ms": 100,
    });
    let r = client
        .post(format!("{base}/v1/jobs"))
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned()
}

/// The job this replica (its process id prefixes its lease owner name) is running, once it
/// runs one.
async fn running_on(pool: &sqlx::PgPool, replica: &ServerProcess, within: Duration) -> String {
    let owner = format!("{}-%", replica.child.id());
    let started = Instant::now();
    loop {
        let id: Option<String> = sqlx::query_scalar(
            "SELECT id FROM jobs WHERE state = 'running' AND lease_owner LIKE $1 LIMIT 1",
        )
        .bind(&owner)
        .fetch_optional(pool)
        .await
        .unwrap();
        if let Some(id) = id {
            return id;
        }
        assert!(started.elapsed() < within, "replica never ran a job");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

async fn wait_all_succeeded(client: &reqwest::Client, base: &str, ids: &[String]) {
    let started = Instant::now();
    for id in ids {
        loop {
            let job = job_state(client, base, id).await;
            if job["state"] == "succeeded" {
                break;
            }
            assert!(
                job["state"] == "queued" || job["state"] == "running",
                "{job}"
            );
            assert!(started.elapsed() < Duration::from_secs(90), "{job}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}

/// Job id → outcomes logged by the replica ("job ended" lines).
fn outcomes(log: &[Value]) -> BTreeMap<String, Vec<String>> {
    let mut by_job: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for entry in log {
        if entry["fields"]["message"] == "job ended" {
            by_job
                .entry(entry["fields"]["job"].as_str().unwrap().to_owned())
                .or_default()
                .push(entry["fields"]["outcome"].as_str().unwrap().to_owned());
        }
    }
    by_job
}

async fn count(pool: &sqlx::PgPool, table: &str) -> i64 {
    sqlx::query_scalar(sqlx::AssertSqlSafe(format!("SELECT count(*) FROM {table}")))
        .fetch_one(pool)
        .await
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_spread_over_three_replicas_survive_a_sigkill_and_finish_exactly_once() {
    let db = TestDatabase::postgres().await;
    let mut replicas: Vec<ServerProcess> = (0..3)
        .map(|_| ServerProcess::start(db.url(), &REPLICA_ARGS))
        .collect();
    let pool = sqlx::PgPool::connect(db.url()).await.unwrap();
    let client = reqwest::Client::new();
    let mut ids = Vec::new();
    for i in 0..9 {
        ids.push(submit(&client, &replicas[i % 3].base, i, 12).await);
    }
    // Kill replica 0 in the middle of a job.
    let doomed = running_on(&pool, &replicas[0], Duration::from_secs(30)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    replicas[0].kill();
    let killed_at = Instant::now();

    // Every job, read through a surviving replica, ends succeeded.
    wait_all_succeeded(&client, &replicas[1].base, &ids).await;
    let rescued = job_state(&client, &replicas[2].base, &doomed).await;
    assert_eq!(
        rescued["attempts"], 2,
        "the killed replica's job ran again: {rescued}"
    );
    assert!(
        killed_at.elapsed() < Duration::from_secs(60),
        "rescue took {:?}",
        killed_at.elapsed()
    );

    // Exactly once: one stored result per job, and one "succeeded" among all replicas' logs.
    for table in ["plan_records", "energy_metrics"] {
        assert_eq!(count(&pool, table).await, 9, "{table}");
    }
    let logs: Vec<BTreeMap<String, Vec<String>>> =
        replicas.iter().map(|r| outcomes(&r.drain_log())).collect();
    for id in &ids {
        let successes: usize = logs
            .iter()
            .map(|l| {
                l.get(id)
                    .map_or(0, |o| o.iter().filter(|x| *x == "succeeded").count())
            })
            .sum();
        assert_eq!(successes, 1, "job {id}: {logs:?}");
    }
    assert!(
        !logs[0]
            .get(&doomed)
            .is_some_and(|o| o.contains(&"succeeded".to_string())),
        "the killed replica did not finish its job"
    );
    let finishers = logs
        .iter()
        .filter(|l| l.values().any(|o| o.contains(&"succeeded".to_string())))
        .count();
    assert!(
        finishers >= 2,
        "jobs were spread over the replicas: {logs:?}"
    );
    let energy = get_json(&client, &format!("{}/v1/metrics/energy", replicas[2].base)).await;
    assert_eq!(energy["jobs"], 9, "{energy}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replica_paused_past_its_lease_cannot_write_the_result_of_the_rescued_job() {
    let db = TestDatabase::postgres().await;
    let replicas: Vec<ServerProcess> = (0..2)
        .map(|_| ServerProcess::start(db.url(), &REPLICA_ARGS))
        .collect();
    let pool = sqlx::PgPool::connect(db.url()).await.unwrap();
    let client = reqwest::Client::new();
    let id = submit(&client, &replicas[0].base, 0, 30).await;
    // Whichever replica claimed it is paused (SIGSTOP) well past its 2 s lease.
    let (paused, other) = tokio::select! {
        id0 = running_on(&pool, &replicas[0], Duration::from_secs(30)) => (0, { let _ = id0; 1 }),
        id1 = running_on(&pool, &replicas[1], Duration::from_secs(30)) => (1, { let _ = id1; 0 }),
    };
    replicas[paused].signal("STOP");
    wait_all_succeeded(&client, &replicas[other].base, std::slice::from_ref(&id)).await;
    replicas[paused].signal("CONT");

    // The resumed replica finds its lease gone at its next heartbeat and discards its work.
    let started = Instant::now();
    let mut paused_log = Vec::new();
    while !outcomes(&paused_log).contains_key(&id) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{paused_log:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
        paused_log.extend(replicas[paused].drain_log());
    }
    assert_eq!(outcomes(&paused_log)[&id], vec!["lost".to_string()]);
    let job = job_state(&client, &replicas[paused].base, &id).await;
    assert_eq!(
        (job["state"].as_str(), job["attempts"].as_u64()),
        (Some("succeeded"), Some(2))
    );
    assert_eq!(count(&pool, "plan_records").await, 1);
    let other_log = outcomes(&replicas[other].drain_log());
    assert_eq!(other_log[&id], vec!["succeeded".to_string()]);
}
