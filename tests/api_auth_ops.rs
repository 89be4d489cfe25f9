//! Access control in operation: per-token and per-IP rate limits (429 with Retry-After),
//! tokens never stored in the database (nor in logs: `api_auth_logs.rs`), the refusal to serve a non-loopback address
//! without tokens, and `mmplan token hash`.

use crate::common;

use common::auth::{ADMIN, ALICE, ALL_TOKENS, BOB, READER, spawn_app_with_tokens};
use common::{job, spawn_app_with};
use mmplan::app::Application;
use mmplan::config::ServeArgs;
use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};
use std::sync::Arc;

#[tokio::test]
async fn a_token_over_its_burst_gets_429_with_retry_after_and_others_do_not() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |c| {
        c.rate_limit_per_minute = 1;
        c.rate_limit_burst = 3;
    })
    .await;
    for _ in 0..3 {
        assert_eq!(app.get_as(&ALICE, "/v1/jobs").await.status(), 200);
    }
    let r = app.get_as(&ALICE, "/v1/jobs").await;
    assert_eq!(r.status(), 429);
    let retry: u64 = r.headers()["retry-after"]
        .to_str()
        .unwrap()
        .parse()
        .unwrap();
    // One request per minute refills the bucket.
    assert!((1..=60).contains(&retry), "{retry}");
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["type"], "urn:mmplan:problem:rate-limited");
    assert_eq!(body["instance"], "/v1/jobs");
    // POSTs count against the same bucket.
    assert_eq!(
        app.submit_as(&ALICE, &job(&[[1.0, 1.0]])).await.status(),
        429
    );
    assert_eq!(app.get_as(&BOB, "/v1/jobs").await.status(), 200);
    assert_eq!(app.get_as(&READER, "/v1/jobs").await.status(), 200);
    for _ in 0..5 {
        let r = app.client.get(app.url("/livez")).send().await.unwrap();
        assert_eq!(r.status(), 200, "health probes are not limited");
    }
}

#[tokio::test]
async fn without_access_control_each_client_address_is_limited() {
    let app = spawn_app_with(|c| {
        c.rate_limit_per_minute = 1;
        c.rate_limit_burst = 2;
    })
    .await;
    for _ in 0..2 {
        let r = app.client.get(app.url("/v1/jobs")).send().await.unwrap();
        assert_eq!(r.status(), 200);
    }
    let r = app.client.get(app.url("/v1/jobs")).send().await.unwrap();
    assert_eq!(r.status(), 429);
    assert!(r.headers().contains_key("retry-after"));
}

#[tokio::test]
async fn guessing_tokens_is_rate_limited_by_address() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |c| {
        c.rate_limit_per_minute = 1;
        c.rate_limit_burst = 2;
    })
    .await;
    let guesses: Vec<u16> = guess_statuses(&app, 3).await;
    assert_eq!(guesses, vec![401, 401, 429]);
    assert_eq!(app.get_as(&ADMIN, "/v1/jobs").await.status(), 200);
}

async fn guess_statuses(app: &common::TestApp, n: usize) -> Vec<u16> {
    let mut statuses = Vec::new();
    for i in 0..n {
        let r = app
            .client
            .get(app.url("/v1/jobs"))
            .bearer_auth(format!("guess-{i}"))
            .send()
            .await
            .unwrap();
        statuses.push(r.status().as_u16());
    }
    statuses
}

#[tokio::test]
async fn tokens_are_not_stored_in_the_database() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    let id = app.submit_ok_as(&ALICE, &job(&[[1.0, 1.0]])).await;
    let path = app.database_url.trim_start_matches("sqlite://").to_owned();
    app.shutdown.shutdown();
    let _ = app.server.await;
    let mut bytes = std::fs::read(&path).unwrap();
    bytes.extend(std::fs::read(format!("{path}-wal")).unwrap_or_default());
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains(&id) && text.contains("alice"));
    assert!(!text.contains(ALICE.token));
    assert!(!text.contains(&mmplan::auth::hash_token(ALICE.token)));
}

#[tokio::test]
async fn the_service_refuses_a_non_loopback_address_without_tokens() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("never.db");
    let config = ServeArgs::with(
        "0.0.0.0:0".parse().unwrap(),
        format!("sqlite://{}", db.display()),
    );
    let engine = Arc::new(common::engine::TestEngine);
    let err = match Application::build(config, engine).await {
        Ok(_) => panic!("the service started on 0.0.0.0 without tokens"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        err.contains("refusing to listen on the non-loopback address 0.0.0.0:0"),
        "{err}"
    );
    assert!(!err.contains('\n'));
    assert!(!db.exists(), "nothing is opened before the check");
}

#[test]
fn the_binary_refuses_a_non_loopback_address_and_hashes_tokens() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .args(["serve", "--listen", "0.0.0.0:0"])
        .env(
            "DATABASE_URL",
            format!("sqlite://{}", dir.path().join("x.db").display()),
        )
        .env_remove("MMPLAN_TOKENS")
        .env_remove("MMPLAN_TOKENS_FILE")
        .env_remove("MMPLAN_AUTH")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8(out.stderr).unwrap();
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("mmplan: refusing to listen on the non-loopback address"),
        "{stderr}"
    );

    let mut child = Command::new(env!("CARGO_BIN_EXE_mmplan"))
        .args(["token", "hash", "--name", "ci", "--role", "submit"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"abc\n").unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        "ci:submit:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad\n"
    );
}
