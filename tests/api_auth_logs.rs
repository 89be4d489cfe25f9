//! Tokens never appear in the logs: every log line of the service, at TRACE level, is captured
//! while tokens are used, refused and malformed, and searched for the token strings.

use crate::common;

use common::auth::{ADMIN, ALICE, ALL_TOKENS, BOB, READER, TestToken, spawn_app_with_tokens};
use common::job;
use std::io::Write;
use std::sync::{Arc, Mutex};

/// A `tracing` writer into a shared buffer.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

// The only test of this binary: its subscriber is global, so every thread of the service
// (HTTP tasks, workers) logs into the buffer, and no other test races its installation.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokens_never_appear_in_the_logs() {
    let captured = Captured::default();
    let writer = captured.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_max_level(tracing::Level::TRACE)
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    tracing::subscriber::set_global_default(subscriber).unwrap();
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    let id = app.submit_ok_as(&ALICE, &job(&[[1.0, 1.0]])).await;
    let _ = app.get_as(&BOB, &format!("/v1/jobs/{id}")).await;
    let _ = app.submit_as(&READER, &job(&[[2.0, 1.0]])).await;
    let _ = app.get_as(&ADMIN, "/v1/jobs").await;
    let wrong = TestToken {
        name: "x",
        role: "admin",
        token: "tok-wrong-a1b2c3d4e5",
    };
    let _ = app.get_as(&wrong, "/v1/jobs").await;
    let _ = app
        .client
        .get(app.url("/v1/jobs"))
        .header("authorization", "Basic dG9rLWJhc2ljLXNlY3JldA==")
        .send()
        .await
        .unwrap();
    let logs = String::from_utf8(captured.0.lock().unwrap().clone()).unwrap();
    assert!(logs.contains("/v1/jobs"), "requests were logged:\n{logs}");
    assert!(logs.contains("started processing request"), "{logs}");
    assert!(logs.contains("without a valid bearer token"), "{logs}");
    for token in ALL_TOKENS.iter().chain([&wrong]) {
        assert!(
            !logs.contains(token.token),
            "{} in the logs:\n{logs}",
            token.name
        );
    }
    assert!(!logs.contains("dG9rLWJhc2ljLXNlY3JldA"));
}
