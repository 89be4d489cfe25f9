//! The request timeout (`--request-timeout-seconds`), over real HTTP: a request whose answer
//! has not started within it is answered 503 `request-timeout` (problem+json, `Retry-After`)
//! at the timeout and leaves nothing behind; quick requests are answered as usual, and the
//! event stream of a job outlasts the timeout until the job ends.

use crate::common;

use common::spawn_app_with;
use serde_json::{Value, json};
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_millis(500);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_request_is_answered_503_at_the_timeout_and_the_event_stream_outlasts_it() {
    let app = spawn_app_with(|c| c.request_timeout_s = TIMEOUT.as_secs_f64()).await;

    // Accepting this document takes 3 s: the answer comes at the timeout.
    let started = Instant::now();
    let slow = app
        .submit(&json!({ "tasks": [[1.0, 1.0]], "validate_sleep_ms": 3000 }))
        .await;
    let waited = started.elapsed();
    assert_eq!(slow.status(), 503);
    assert_eq!(slow.headers()["content-type"], "application/problem+json");
    assert_eq!(slow.headers()["retry-after"], "5");
    let problem: Value = slow.json().await.unwrap();
    assert_eq!(problem["type"], "urn:mmplan:problem:request-timeout");
    assert_eq!(problem["status"], 503);
    assert_eq!(problem["instance"], "/v1/jobs");
    assert!(
        problem["detail"].as_str().unwrap().contains("0.5 s"),
        "{problem}"
    );
    assert!(
        waited >= TIMEOUT && waited < Duration::from_millis(2500),
        "answered after {waited:?}"
    );

    // Quick requests are answered; a job planned for longer than the timeout streams its
    // events until it ends.
    assert_eq!(app.get_json("/livez").await["status"], "ok");
    let id = app
        .submit_ok(&json!({ "tasks": [[1.0, 1.0]], "iterations": 6, "sleep_ms": 250 }))
        .await;
    let started = Instant::now();
    let mut events = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/events")))
        .send()
        .await
        .unwrap();
    assert_eq!(events.status(), 200);
    let mut text = String::new();
    while let Some(chunk) = events.chunk().await.unwrap() {
        text.push_str(std::str::from_utf8(&chunk).unwrap());
    }
    let streamed = started.elapsed();
    assert!(text.contains("event: end"), "{text}");
    assert!(text.contains("\"succeeded\""), "{text}");
    assert!(streamed > 2 * TIMEOUT, "the stream lasted {streamed:?}");
    app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    // The request that timed out stored no job.
    assert_eq!(app.job_count().await, 1);
}
