//! Access control over real HTTP: 401 without or with a wrong token, 403 for a role that may
//! not, owners see only their own jobs (others' answer 404), read and admin tokens see all,
//! public health and metrics endpoints. Rate limits, logs and start-up checks are in
//! `api_auth_ops.rs`.

use crate::common;

use common::auth::{ADMIN, ALICE, ALL_TOKENS, BOB, READER, TestToken, spawn_app_with_tokens};
use common::job;
use serde_json::Value;

async fn problem(response: reqwest::Response, status: u16) -> Value {
    assert_eq!(response.status(), status);
    assert_eq!(
        response.headers()["content-type"],
        "application/problem+json"
    );
    let body: Value = response.json().await.unwrap();
    assert_eq!(body["status"], status);
    assert!(body["instance"].as_str().unwrap().starts_with('/'));
    body
}

#[tokio::test]
async fn requests_without_a_token_get_401_with_a_bearer_challenge() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    let r = app.submit(&job(&[[1.0, 1.0]])).await;
    let challenge = r.headers()["www-authenticate"].to_str().unwrap().to_owned();
    assert_eq!(challenge, "Bearer realm=\"mmplan\"");
    let body = problem(r, 401).await;
    assert_eq!(body["type"], "urn:mmplan:problem:unauthorized");
    for path in ["/v1/jobs", "/v1/metrics/energy", "/v1/nowhere"] {
        let r = app.client.get(app.url(path)).send().await.unwrap();
        assert!(
            r.headers()["www-authenticate"]
                .to_str()
                .unwrap()
                .starts_with("Bearer")
        );
        problem(r, 401).await;
    }
    assert_eq!(
        app.listed_ids_as(&ADMIN).await.len(),
        0,
        "nothing was queued"
    );
}

#[tokio::test]
async fn a_wrong_or_malformed_token_gets_401() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    let wrong = TestToken {
        name: "mallory",
        role: "admin",
        token: "tok-guessed-000000",
    };
    let r = app.get_as(&wrong, "/v1/jobs").await;
    let challenge = r.headers()["www-authenticate"].to_str().unwrap().to_owned();
    assert!(challenge.contains("error=\"invalid_token\""), "{challenge}");
    problem(r, 401).await;
    // The digest of a valid token is not a token.
    let digest = mmplan::auth::hash_token(ADMIN.token);
    let r = app
        .client
        .get(app.url("/v1/jobs"))
        .bearer_auth(&digest)
        .send()
        .await
        .unwrap();
    problem(r, 401).await;
    for header in [format!("Basic {}", ADMIN.token), "Bearer".to_owned()] {
        let r = app
            .client
            .get(app.url("/v1/jobs"))
            .header("authorization", header)
            .send()
            .await
            .unwrap();
        problem(r, 401).await;
    }
    assert_eq!(app.get_as(&ADMIN, "/v1/jobs").await.status(), 200);
}

#[tokio::test]
async fn health_and_metrics_need_no_token() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    for path in ["/livez", "/readyz", "/metrics"] {
        let r = app.client.get(app.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
    }
}

#[tokio::test]
async fn a_read_token_reads_everything_but_cannot_submit_or_cancel() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |c| c.concurrent_jobs = Some(0)).await;
    let id = app.submit_ok_as(&ALICE, &job(&[[1.0, 1.0]])).await;
    let body = problem(app.submit_as(&READER, &job(&[[2.0, 2.0]])).await, 403).await;
    assert_eq!(body["type"], "urn:mmplan:problem:forbidden");
    assert!(body["detail"].as_str().unwrap().contains("read token"));
    problem(
        app.post_as(&READER, &format!("/v1/jobs/{id}/cancel")).await,
        403,
    )
    .await;
    assert_eq!(app.listed_ids_as(&READER).await, vec![id.clone()]);
    let r = app.get_as(&READER, &format!("/v1/jobs/{id}")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["state"], "queued");
    assert_eq!(
        app.get_as(&READER, "/v1/metrics/energy").await.status(),
        200
    );
}

#[tokio::test]
async fn a_submit_token_sees_only_its_own_jobs_and_others_answer_404() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |_| {}).await;
    let a = app.submit_ok_as(&ALICE, &job(&[[1.0, 1.0]])).await;
    let b = app.submit_ok_as(&BOB, &job(&[[2.0, 1.0]])).await;
    for id in [&a, &b] {
        let admin_view = app.get_as(&ADMIN, &format!("/v1/jobs/{id}")).await;
        assert_eq!(admin_view.status(), 200);
    }
    // Wait (as admin) until both succeeded, so the result downloads exist.
    for id in [&a, &b] {
        let started = std::time::Instant::now();
        loop {
            let r = app.get_as(&ADMIN, &format!("/v1/jobs/{id}")).await;
            let job: Value = r.json().await.unwrap();
            if job["state"] == "succeeded" {
                break;
            }
            assert!(started.elapsed().as_secs() < 30, "{job}");
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
    }
    assert_eq!(app.listed_ids_as(&ALICE).await, vec![a.clone()]);
    assert_eq!(app.listed_ids_as(&BOB).await, vec![b.clone()]);
    let mut all = app.listed_ids_as(&ADMIN).await;
    all.sort();
    let mut expected = vec![a.clone(), b.clone()];
    expected.sort();
    assert_eq!(all, expected);

    let own = app.get_as(&ALICE, &format!("/v1/jobs/{a}")).await;
    assert_eq!(own.json::<Value>().await.unwrap()["owner"], "alice");
    for suffix in ["", "/plan", "/trajectory", "/history", "/events"] {
        let theirs = app.get_as(&ALICE, &format!("/v1/jobs/{b}{suffix}")).await;
        let body = problem(theirs, 404).await;
        assert_eq!(body["detail"], format!("no job {b}"), "{suffix}");
        let mine = app.get_as(&ALICE, &format!("/v1/jobs/{a}{suffix}")).await;
        assert_eq!(mine.status(), 200, "{suffix}");
    }
    // The same answer as for a job that does not exist.
    let missing = "01890000-0000-7000-8000-000000000000";
    let body = problem(
        app.get_as(&ALICE, &format!("/v1/jobs/{missing}")).await,
        404,
    )
    .await;
    assert_eq!(body["detail"], format!("no job {missing}"));
    problem(
        app.post_as(&ALICE, &format!("/v1/jobs/{b}/cancel")).await,
        404,
    )
    .await;
    // Fleet-wide metrics are for read and admin tokens.
    problem(app.get_as(&ALICE, "/v1/metrics/energy").await, 403).await;
    assert_eq!(app.get_as(&ADMIN, "/v1/metrics/energy").await.status(), 200);
}

#[tokio::test]
async fn owners_and_admins_cancel_and_an_idempotency_key_stays_with_its_owner() {
    let app = spawn_app_with_tokens(&ALL_TOKENS, |c| c.concurrent_jobs = Some(0)).await;
    let submit = |token: &'static TestToken, key: &'static str| {
        app.client
            .post(app.url("/v1/jobs"))
            .bearer_auth(token.token)
            .header("idempotency-key", key)
            .json(&job(&[[1.0, 3.0]]))
            .send()
    };
    let first = submit(&ALICE, "order-17").await.unwrap();
    assert_eq!(first.status(), 202);
    let a: Value = first.json().await.unwrap();
    let replay = submit(&ALICE, "order-17").await.unwrap();
    assert_eq!(replay.headers()["idempotent-replayed"], "true");
    // Bob's use of the key neither replays nor names Alice's job.
    let body = problem(submit(&BOB, "order-17").await.unwrap(), 400).await;
    let id = a["id"].as_str().unwrap();
    assert!(!body.to_string().contains(id), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("another client"));

    let r = app.post_as(&ALICE, &format!("/v1/jobs/{id}/cancel")).await;
    assert_eq!(r.status(), 200);
    let other = app.submit_ok_as(&BOB, &job(&[[2.0, 3.0]])).await;
    let r = app
        .post_as(&ADMIN, &format!("/v1/jobs/{other}/cancel"))
        .await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["owner"], "bob");
}
