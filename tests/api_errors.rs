//! Failing jobs (panic, NaN, infeasible, over budget) fail alone; a full queue answers 503;
//! downloads refuse what they cannot serve; shutdown drains.

use crate::common;

use common::{job, spawn_app_with, spawn_manual_app};
use mmplan::runner::worker::JobOutcome;
use serde_json::{Value, json};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panicking_job_fails_alone_and_the_service_goes_on() {
    let app = spawn_manual_app().await;
    let bad = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "panic": true }))
        .await;
    let good = app.submit_ok(&job(&[[2.0, 2.0]])).await;
    let outcome = app.worker.process_next_job().await.unwrap();
    let JobOutcome::Failed(id, reason) = outcome else {
        panic!("{outcome:?}")
    };
    assert_eq!(id.to_string(), bad);
    assert!(
        reason.contains("panicked: test engine told to panic"),
        "{reason}"
    );
    assert!(matches!(
        app.worker.process_next_job().await.unwrap(),
        JobOutcome::Succeeded(_)
    ));
    let failed = app.get_json(&format!("/v1/jobs/{bad}")).await;
    assert_eq!(failed["state"], "failed");
    assert_eq!(
        app.get_json(&format!("/v1/jobs/{good}")).await["state"],
        "succeeded"
    );
    app.get_json("/livez").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn nan_results_and_infeasible_jobs_fail_with_a_reason_and_store_no_result() {
    let app = spawn_manual_app().await;
    let nan = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "nan": true }))
        .await;
    let infeasible = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "infeasible": true }))
        .await;
    app.worker.process_next_job().await.unwrap();
    app.worker.process_next_job().await.unwrap();
    let nan_job = app.get_json(&format!("/v1/jobs/{nan}")).await;
    assert_eq!(nan_job["state"], "failed");
    let reason = nan_job["failure_reason"].as_str().unwrap();
    assert!(
        reason.contains("non-finite number at result.plan.samples[0].q[2]"),
        "{reason}"
    );
    assert_eq!(nan_job["failure"]["type"], "internal-error", "{nan_job}");
    assert_eq!(nan_job["failure"]["detail"], reason);
    let r = app
        .client
        .get(app.url(&format!("/v1/jobs/{nan}/trajectory")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 409);
    let other = app.get_json(&format!("/v1/jobs/{infeasible}")).await;
    assert_eq!(
        other["failure_reason"],
        "infeasible: tasks[0] cannot be reached"
    );
    assert_eq!(other["failure"]["type"], "infeasible-plan", "{other}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_over_its_time_budget_fails() {
    let app = spawn_app_with(|c| c.job_time_budget_s = 0.2).await;
    let id = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "iterations": 5000, "sleep_ms": 5 }))
        .await;
    let done = app.wait_for_end(&id, Duration::from_secs(10)).await;
    assert_eq!(done["state"], "failed");
    assert_eq!(done["failure_reason"], "time budget of 0.2 s exceeded");
    assert_eq!(done["failure"]["type"], "time-budget-exceeded", "{done}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_503_with_retry_after_but_replays_still_work() {
    let app = spawn_app_with(|c| {
        c.concurrent_jobs = Some(0);
        c.queue_capacity = 2;
    })
    .await;
    let keyed = |n: f64| {
        app.client
            .post(app.url("/v1/jobs"))
            .header("idempotency-key", format!("k{n}"))
            .json(&job(&[[n, 1.0]]))
            .send()
    };
    assert_eq!(keyed(1.0).await.unwrap().status(), 202);
    assert_eq!(keyed(2.0).await.unwrap().status(), 202);
    let full = keyed(3.0).await.unwrap();
    assert_eq!(full.status(), 503);
    assert_eq!(full.headers()["retry-after"], "5");
    assert_eq!(
        full.json::<Value>().await.unwrap()["type"],
        "urn:mmplan:problem:queue-full"
    );
    assert_eq!(
        keyed(1.0).await.unwrap().status(),
        202,
        "a replay is not a new job"
    );
    app.worker.process_next_job().await.unwrap();
    assert_eq!(keyed(3.0).await.unwrap().status(), 202);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn trajectory_downloads_refuse_unknown_formats_and_unfinished_jobs() {
    let app = spawn_manual_app().await;
    let id = app.submit_ok(&job(&[[1.0, 1.0]])).await;
    let url = app.url(&format!("/v1/jobs/{id}/trajectory"));
    assert_eq!(app.client.get(&url).send().await.unwrap().status(), 409);
    app.worker.process_next_job().await.unwrap();
    let r = app
        .client
        .get(format!("{url}?format=xml"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);
    let r = app
        .client
        .get(&url)
        .header("accept", "text/html")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 406);
    let r = app
        .client
        .get(&url)
        .header("accept", "text/html, */*;q=0.1")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_fails_readiness_closes_streams_and_requeues_the_running_job() {
    let app = spawn_app_with(|c| c.drain_s = 0.5).await;
    let id = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "iterations": 5000, "sleep_ms": 5 }))
        .await;
    app.wait_for_running(&id).await;
    let mut events = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/events")))
        .send()
        .await
        .unwrap();
    app.get_json("/readyz").await;
    app.shutdown.shutdown();
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert_eq!(
        app.client
            .get(app.url("/readyz"))
            .send()
            .await
            .unwrap()
            .status(),
        503
    );
    assert_eq!(app.submit(&job(&[[1.0, 1.0]])).await.status(), 503);
    let mut text = String::new();
    while let Some(chunk) = events.chunk().await.unwrap() {
        text.push_str(std::str::from_utf8(&chunk).unwrap());
    }
    assert!(text.contains("event: shutdown"), "{text}");
    tokio::time::timeout(Duration::from_secs(10), app.server)
        .await
        .expect("stops within the drain period")
        .unwrap()
        .unwrap();
    let store = mmplan::store::Store::open(&app.database_url, 1)
        .await
        .unwrap();
    let job = store.job(id.parse().unwrap()).await.unwrap().unwrap();
    assert_eq!(job.state, mmplan::store::JobState::Queued);
    assert_eq!(job.attempts, 1);
}
