//! The same plan whatever the load: an optimizer job and seed planned over HTTP alone, beside
//! three other jobs, and while two CPU-bound programs of the test's own run on the host give
//! the bit-identical plan; a plan the time budget cuts short says so on the job, the plan
//! and the metrics, and with `on_time_budget: fail` the job fails with
//! `time-budget-exceeded` instead.

use crate::common;

use common::{TestApp, spawn_planner_app};
use serde_json::Value;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// Longest wait for one job; a limit on the test, not a measurement.
const JOB_WAIT: Duration = Duration::from_secs(600);

fn case(n: u32) -> Value {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = "optimized".into();
    doc
}

/// Thesis case 1 with a small iteration cap (the job under test), seed `seed`.
fn small_job(seed: u64) -> Value {
    let mut doc = case(1);
    doc["planner"]["max_iterations"] = 30.into();
    doc["planner"]["seed"] = seed.into();
    doc
}

/// The plan body without what is not part of the deterministic plan (wall times).
fn deterministic(mut plan: Value) -> Value {
    let report = plan["optimization"]
        .as_object_mut()
        .expect("an optimizer plan");
    assert!(report.remove("wall_time_s").is_some());
    assert!(report.remove("stage1_wall_time_s").is_some());
    plan
}

/// Wait for `id` to succeed uncut; its plan without wall times.
async fn uncut_plan(app: &TestApp, id: &str) -> Value {
    let end = app.wait_for_end(id, JOB_WAIT).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    assert_eq!(end["truncated"], Value::Null, "{end}");
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    assert!(plan["optimization"].get("truncated").is_none(), "{plan}");
    deterministic(plan)
}

/// Two busy loops (`sh -c 'while :; do :; done'`) at normal priority, stopped by PID when
/// dropped.
struct BusyPrograms(Vec<Child>);

impl BusyPrograms {
    fn start(n: usize) -> Self {
        BusyPrograms(
            (0..n)
                .map(|_| {
                    Command::new("sh")
                        .args(["-c", "while :; do :; done"])
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .spawn()
                        .expect("a busy loop starts")
                })
                .collect(),
        )
    }

    fn pids(&self) -> Vec<u32> {
        self.0.iter().map(Child::id).collect()
    }
}

impl Drop for BusyPrograms {
    fn drop(&mut self) {
        for child in &mut self.0 {
            // SIGKILL to the child's PID, then reap it.
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Whether process `pid` is still running (not reaped and not a zombie).
fn running(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| !s.contains(") Z "))
        .unwrap_or(false)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_gives_the_same_plan_alone_beside_three_jobs_and_beside_busy_programs() {
    let app = spawn_planner_app(|c| c.concurrent_jobs = Some(4)).await;
    let job = small_job(3);

    let alone = app.submit_ok(&job).await;
    let alone = uncut_plan(&app, &alone).await;

    // Beside three other jobs, all four running at once.
    let mut others = vec![small_job(4), small_job(5), case(2)];
    others[2]["planner"]["max_iterations"] = 30.into();
    let mut ids = vec![app.submit_ok(&job).await];
    for other in &others {
        ids.push(app.submit_ok(other).await);
    }
    let beside_jobs = uncut_plan(&app, &ids[0]).await;
    for id in &ids[1..] {
        uncut_plan(&app, id).await;
    }
    assert_eq!(beside_jobs, alone, "beside three other jobs");

    // Beside two CPU-bound programs, at normal priority, for as long as the job runs.
    let busy = BusyPrograms::start(2);
    let pids = busy.pids();
    let id = app.submit_ok(&job).await;
    let beside_busy = uncut_plan(&app, &id).await;
    assert!(
        pids.iter().all(|&p| running(p)),
        "the busy loops ran throughout"
    );
    drop(busy);
    assert!(
        pids.iter().all(|&p| !running(p)),
        "the busy loops are stopped"
    );
    assert_eq!(beside_busy, alone, "beside two busy programs");
}

/// Thesis case 1 with a budget no search fits in: stage 1 is cut after its first iteration.
fn cut_job(on_time_budget: &str) -> Value {
    let mut doc = case(1);
    doc["planner"]["max_iterations"] = 400.into();
    doc["planner"]["time_budget_s"] = 0.001.into();
    doc["planner"]["on_time_budget"] = on_time_budget.into();
    doc
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plan_the_budget_cuts_short_is_marked_on_the_job_the_plan_and_the_metrics() {
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(&cut_job("truncate")).await;
    let end = app.wait_for_end(&id, JOB_WAIT).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let t = &end["truncated"];
    assert_eq!(t["reason"], "time_budget", "{end}");
    assert_eq!(t["stage"], 1, "{end}");
    assert_eq!(t["clock"], "cpu", "{end}");
    assert_eq!(t["budget_s"], 0.001, "{end}");
    assert!(t["used_s"].as_f64().unwrap() >= 0.001, "{end}");
    assert!(t["searches"].as_u64().unwrap() >= 1, "{end}");

    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let report = &plan["optimization"];
    assert_eq!(&report["truncated"], t, "{report}");
    assert_eq!(plan["feasible"], true);
    // Never worse than the feasible benchmark plan the job has.
    let total = plan["summary"]["energy_j"]["total"].as_f64().unwrap();
    let benchmark = report["benchmark_energy_j"].as_f64().unwrap();
    assert!(
        total <= benchmark,
        "{total} J against the benchmark's {benchmark} J"
    );

    let metrics = app.get_text("/metrics").await;
    assert!(
        metrics
            .lines()
            .any(|l| l.starts_with("mmplan_plans_truncated_total{reason=\"time_budget\"} ")),
        "{metrics}"
    );
    // The dashboard marks such a job.
    let dashboard = app.get_text("/").await;
    assert!(dashboard.contains("truncatedMark(j)"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_on_time_budget_fail_a_job_the_budget_cuts_fails_with_time_budget_exceeded() {
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(&cut_job("fail")).await;
    let end = app.wait_for_end(&id, JOB_WAIT).await;
    assert_eq!(end["state"], "failed", "{end}");
    assert_eq!(end["failure"]["type"], "time-budget-exceeded", "{end}");
    let detail = end["failure"]["detail"].as_str().unwrap();
    assert!(
        detail.contains("planner.time_budget_s = 0.001 s of CPU time"),
        "{detail}"
    );
    assert_eq!(end["truncated"], Value::Null);
    let r = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/plan")))
        .send()
        .await
        .unwrap();
    assert_ne!(r.status(), 200, "no plan for a failed job");
}
