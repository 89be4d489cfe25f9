//! A table of bad requests: each gets the right 4xx problem+json and stores nothing.

use crate::common;

use common::{spawn_manual_app, spawn_planner_app};
use mmplan::runner::worker::JobOutcome;
use serde_json::{Value, json};

struct Case {
    name: &'static str,
    method: &'static str,
    path: String,
    content_type: Option<&'static str>,
    headers: Vec<(&'static str, String)>,
    body: Vec<u8>,
    status: u16,
    field: Option<&'static str>,
}

fn post(
    name: &'static str,
    body: impl Into<Vec<u8>>,
    status: u16,
    field: Option<&'static str>,
) -> Case {
    Case {
        name,
        method: "POST",
        path: "/v1/jobs".into(),
        content_type: Some("application/json"),
        headers: vec![],
        body: body.into(),
        status,
        field,
    }
}

fn get(name: &'static str, path: impl Into<String>, status: u16) -> Case {
    Case {
        name,
        method: "GET",
        path: path.into(),
        content_type: None,
        headers: vec![],
        body: vec![],
        status,
        field: None,
    }
}

fn cases() -> Vec<Case> {
    let many: Vec<[f64; 2]> = vec![[1.0, 1.0]; 2000];
    let unknown_id = "01a27313-1cc0-7391-af33-5a09513a36f8";
    vec![
        post("malformed JSON", r#"{"tasks": ["#, 400, None),
        post("empty body", "", 400, None),
        post("NaN literal", r#"{"tasks":[[NaN,1]]}"#, 400, None),
        post("number out of range", r#"{"tasks":[[1e400,1]]}"#, 400, None),
        post(
            "NaN via a string",
            r#"{"tasks":[["NaN",1]]}"#,
            422,
            Some("$"),
        ),
        post("wrong type", r#"{"tasks":"here"}"#, 422, Some("$")),
        post(
            "float where an integer goes",
            r#"{"tasks":[[1,1]],"iterations":1.5}"#,
            422,
            Some("$"),
        ),
        post(
            "negative count",
            r#"{"tasks":[[1,1]],"iterations":-1}"#,
            422,
            Some("$"),
        ),
        post(
            "unknown field",
            r#"{"tasks":[[1,1]],"colour":"red"}"#,
            422,
            Some("$"),
        ),
        post("missing field", "{}", 422, Some("$")),
        post("not an object", "[1,2]", 422, Some("$")),
        post("no tasks", r#"{"tasks":[]}"#, 422, Some("tasks")),
        post(
            "huge array",
            json!({ "tasks": many }).to_string(),
            422,
            Some("tasks"),
        ),
        post(
            "unreachable task",
            r#"{"tasks":[[1,1],[500,0]]}"#,
            422,
            Some("tasks[1]"),
        ),
        post(
            "too many iterations",
            r#"{"tasks":[[1,1]],"iterations":20000}"#,
            422,
            Some("iterations"),
        ),
        post("oversized body", vec![b' '; 100 * 1024], 413, None),
        Case {
            content_type: Some("text/plain"),
            ..post("wrong media type", r#"{"tasks":[[1,1]]}"#, 415, None)
        },
        Case {
            content_type: None,
            ..post("no media type", r#"{"tasks":[[1,1]]}"#, 415, None)
        },
        Case {
            headers: vec![("idempotency-key", "k".repeat(300))],
            ..post(
                "overlong idempotency key",
                r#"{"tasks":[[1,1]]}"#,
                400,
                None,
            )
        },
        get("bad id", "/v1/jobs/not-a-uuid", 400),
        get("bad id of a download", "/v1/jobs/12345/trajectory", 400),
        get("unknown id", format!("/v1/jobs/{unknown_id}"), 404),
        get(
            "unknown id of a plan",
            format!("/v1/jobs/{unknown_id}/plan"),
            404,
        ),
        Case {
            method: "POST",
            ..get("cancel of a bad id", "/v1/jobs/xyz/cancel", 400)
        },
        get("unknown status filter", "/v1/jobs?status=done", 400),
        get("zero page size", "/v1/jobs?limit=0", 400),
        get("forged cursor", "/v1/jobs?cursor=xyz", 400),
        get("bad time filter", "/v1/jobs?created_after=yesterday", 400),
        get("unknown query parameter", "/v1/jobs?colour=red", 400),
        get(
            "unknown trajectory parameter",
            format!("/v1/jobs/{unknown_id}/trajectory?fmt=csv"),
            400,
        ),
        get("bad energy window", "/v1/metrics/energy?from=garbage", 400),
        get("unknown route", "/v1/nothing", 404),
        Case {
            method: "DELETE",
            ..get("method not allowed", "/v1/jobs", 405)
        },
        Case {
            method: "PUT",
            ..get("method not allowed on health", "/livez", 405)
        },
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_bad_request_gets_its_4xx_problem_and_stores_nothing() {
    let app = spawn_manual_app().await;
    let cases = cases();
    assert!(cases.len() >= 20);
    for case in cases {
        let method = reqwest::Method::from_bytes(case.method.as_bytes()).unwrap();
        let mut request = app
            .client
            .request(method, app.url(&case.path))
            .body(case.body);
        if let Some(ct) = case.content_type {
            request = request.header("content-type", ct);
        }
        for (k, v) in &case.headers {
            request = request.header(*k, v);
        }
        let response = request.send().await.unwrap();
        let name = case.name;
        assert_eq!(response.status().as_u16(), case.status, "{name}");
        assert_eq!(
            response.headers()["content-type"],
            "application/problem+json",
            "{name}"
        );
        let problem: Value = response.json().await.unwrap();
        assert_eq!(problem["status"], case.status, "{name}: {problem}");
        assert!(
            problem["type"].is_string() && problem["title"].is_string(),
            "{name}"
        );
        assert!(
            problem["detail"].as_str().is_some_and(|d| !d.is_empty()),
            "{name}: {problem}"
        );
        let path = case.path.split('?').next().unwrap();
        assert_eq!(problem["instance"], path, "{name}");
        if let Some(field) = case.field {
            assert_eq!(
                problem["type"], "urn:mmplan:problem:validation-error",
                "{name}"
            );
            let errors = problem["errors"].as_array().unwrap();
            assert!(
                errors
                    .iter()
                    .any(|e| e["field"] == field && e["rule"].is_string()),
                "{name}: {problem}"
            );
        }
    }
    assert_eq!(app.job_count().await, 0, "no bad request stored a job");
    assert_eq!(
        app.worker.process_next_job().await.unwrap(),
        JobOutcome::Idle
    );
}

fn thesis_case_1() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/thesis-case1.json");
    std::fs::read_to_string(path).unwrap()
}

async fn post_raw(app: &common::TestApp, body: impl Into<Vec<u8>>) -> (u16, Value) {
    let response = app
        .client
        .post(app.url("/v1/jobs"))
        .header("content-type", "application/json")
        .body(body.into())
        .send()
        .await
        .unwrap();
    let status = response.status().as_u16();
    if status >= 400 {
        assert_eq!(
            response.headers()["content-type"],
            "application/problem+json"
        );
    }
    (status, response.json().await.unwrap())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_planner_answers_400_with_the_position_for_text_that_is_not_json() {
    let app = spawn_planner_app(|_| {}).await;
    let valid = thesis_case_1();
    let compact: Value = serde_json::from_str(&valid).unwrap();
    let compact = compact.to_string();
    let trailing_comma = format!("{},}}", &compact[..compact.len() - 1]);
    let single_quotes = compact.replace('"', "'");
    let truncated = &valid[..valid.len() / 2];
    // (name, body, line, column) as serde_json counts them.
    let truncated_line = truncated.lines().count();
    let truncated_column = truncated.lines().last().unwrap().len();
    let cases: Vec<(&str, Vec<u8>, u64, u64)> = vec![
        ("an open brace", b"{".to_vec(), 1, 1),
        (
            "a truncated document",
            truncated.as_bytes().to_vec(),
            truncated_line as u64,
            truncated_column as u64,
        ),
        (
            "a trailing comma",
            trailing_comma.clone().into_bytes(),
            1,
            trailing_comma.len() as u64,
        ),
        ("single quotes", single_quotes.into_bytes(), 1, 2),
        ("an unterminated array", b"[1,2".to_vec(), 1, 4),
        ("an empty body", vec![], 1, 0),
        (
            "an unknown field, then the end of the text",
            br#"{"colour": 1,"#.to_vec(),
            1,
            13,
        ),
        (
            "text after the document",
            format!("{compact} x").into_bytes(),
            1,
            compact.len() as u64 + 2,
        ),
        (
            "a byte that is not UTF-8",
            b"{\n  \"a\xff\": 1}".to_vec(),
            2,
            5,
        ),
    ];
    for (name, body, line, column) in cases {
        let (status, problem) = post_raw(&app, body).await;
        assert_eq!(status, 400, "{name}: {problem}");
        assert_eq!(
            problem["type"], "urn:mmplan:problem:malformed-body",
            "{name}: {problem}"
        );
        assert_eq!(
            (problem["line"].as_u64(), problem["column"].as_u64()),
            (Some(line), Some(column)),
            "{name}: {problem}"
        );
        let detail = problem["detail"].as_str().unwrap();
        assert!(
            detail.contains(&format!("line {line} column {column}")),
            "{name}: {problem}"
        );
        assert!(problem.get("errors").is_none(), "{name}: {problem}");
    }
    assert_eq!(app.job_count().await, 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_planner_answers_422_with_the_field_path_for_json_of_the_wrong_shape() {
    let app = spawn_planner_app(|c| c.concurrent_jobs = Some(0)).await;
    let valid: Value = serde_json::from_str(&thesis_case_1()).unwrap();
    let with = |edit: &dyn Fn(&mut Value)| {
        let mut doc = valid.clone();
        edit(&mut doc);
        doc.to_string()
    };
    let cases: Vec<(&str, String, &str)> = vec![
        ("an empty object", "{}".into(), "workspace"),
        ("a number", "42".into(), "$"),
        (
            "a wrong type",
            with(&|d| d["workspace"]["x_max_m"] = "east".into()),
            "workspace.x_max_m",
        ),
        (
            "a wrong type in an array",
            with(&|d| d["tasks"][1]["position_m"][2] = json!(true)),
            "tasks[1].position_m[2]",
        ),
        (
            "a missing nested field",
            with(&|d| {
                d["tasks"][0].as_object_mut().unwrap().remove("heading_rad");
            }),
            "tasks[0].heading_rad",
        ),
        (
            "a missing top-level field",
            with(&|d| {
                d.as_object_mut().unwrap().remove("tasks");
            }),
            "tasks",
        ),
        (
            "an unknown field",
            with(&|d| d["planner"]["colour"] = "red".into()),
            "planner.colour",
        ),
    ];
    for (name, body, field) in cases {
        let (status, problem) = post_raw(&app, body).await;
        assert_eq!(status, 422, "{name}: {problem}");
        assert_eq!(
            problem["type"], "urn:mmplan:problem:validation-error",
            "{name}: {problem}"
        );
        let errors = problem["errors"].as_array().unwrap();
        assert_eq!(errors.len(), 1, "{name}: {problem}");
        assert_eq!(errors[0]["field"], field, "{name}: {problem}");
        assert!(
            errors[0]["rule"].as_str().is_some_and(|r| !r.is_empty()),
            "{name}: {problem}"
        );
        assert!(problem.get("line").is_none(), "{name}: {problem}");
    }
    let (status, problem) = post_raw(&app, valid.to_string()).await;
    assert_eq!(status, 202, "the unedited document is valid: {problem}");
}
