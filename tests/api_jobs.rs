//! End-to-end over loopback HTTP with the TestEngine: submit, poll, downloads (JSON, CSV,
//! ROS; ETag/304; gzip), idempotency, cancel, pagination, events, metrics.

use crate::common;

use common::{job, spawn_app, spawn_manual_app};
use flate2::read::GzDecoder;
use mmplan::runner::worker::JobOutcome;
use serde_json::{Value, json};
use std::io::Read;
use std::time::Duration;

const LONG: Duration = Duration::from_secs(30);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_runs_to_success_and_its_trajectory_downloads_in_three_formats() {
    let app = spawn_app().await;
    let response = app.submit(&job(&[[1.0, 0.0], [1.0, 2.0]])).await;
    assert_eq!(response.status(), 202);
    let location = response.headers()["location"].to_str().unwrap().to_owned();
    let created: Value = response.json().await.unwrap();
    assert_eq!(
        location,
        format!("/v1/jobs/{}", created["id"].as_str().unwrap())
    );
    assert_eq!(created["state"], "queued");
    let id = created["id"].as_str().unwrap();
    let done = app.wait_for_end(id, LONG).await;
    assert_eq!(done["state"], "succeeded", "{done}");
    assert_eq!(done["attempts"], 1);
    assert_eq!(done["progress"]["iteration"], 2);

    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    assert_eq!(plan["seed"], 7);
    let history = app.get_json(&format!("/v1/jobs/{id}/history")).await;
    assert!(history["stage1"].is_array() && history["segments"].is_array());

    let table = app.get_json(&format!("/v1/jobs/{id}/trajectory")).await;
    let samples = table["samples"].as_array().unwrap();
    let last = samples.last().unwrap();
    assert_eq!(last["platform_pose_world"], json!([1.0, 2.0, 0.0]));

    let csv = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/trajectory")))
        .header("accept", "text/csv")
        .send()
        .await
        .unwrap();
    assert!(
        csv.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let csv = csv.text().await.unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), samples.len() + 1);
    assert!(lines[0].starts_with("segment,time_s,platform_x_m,platform_y_m"));
    let row: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(row[1], last["time_s"].as_f64().unwrap());
    assert_eq!(row[2..5], [1.0, 2.0, 0.0]);
    assert_eq!(row[11], last["q_rad"][0].as_f64().unwrap());

    let same_csv = app
        .get_text(&format!("/v1/jobs/{id}/trajectory?format=csv"))
        .await;
    assert_eq!(same_csv, csv);
    let ros = app
        .get_json(&format!("/v1/jobs/{id}/trajectory?format=ros"))
        .await;
    assert_eq!(
        ros["arm"]["points"].as_array().unwrap().len(),
        samples.len()
    );
    assert_eq!(ros["arm"]["points"][0]["positions"], samples[0]["q_rad"]);
    assert_eq!(ros["platform"]["joint_names"][2], "platform_theta");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn downloads_carry_strong_etags_answer_304_and_gzip_when_asked() {
    let app = spawn_app().await;
    let id = app.submit_ok(&job(&[[3.0, 4.0]])).await;
    app.wait_for_end(&id, LONG).await;
    let raw = reqwest::Client::builder().no_gzip().build().unwrap();
    let url = app.url(&format!("/v1/jobs/{id}/trajectory?format=csv"));
    let plain = raw.get(&url).send().await.unwrap();
    let etag = plain.headers()["etag"].to_str().unwrap().to_owned();
    assert!(etag.starts_with('"') && !etag.starts_with("W/"), "{etag}");
    let plain_body = plain.bytes().await.unwrap();

    let again = raw
        .get(&url)
        .header("if-none-match", &etag)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), 304);
    assert!(again.bytes().await.unwrap().is_empty());

    let zipped = raw
        .get(&url)
        .header("accept-encoding", "gzip")
        .send()
        .await
        .unwrap();
    assert_eq!(zipped.headers()["content-encoding"], "gzip");
    let zipped_etag = zipped.headers()["etag"].to_str().unwrap().to_owned();
    assert_ne!(zipped_etag, etag);
    let mut unzipped = Vec::new();
    GzDecoder::new(&zipped.bytes().await.unwrap()[..])
        .read_to_end(&mut unzipped)
        .unwrap();
    assert_eq!(unzipped, plain_body);

    let json_etag = raw
        .get(app.url(&format!("/v1/jobs/{id}/trajectory")))
        .send()
        .await
        .unwrap()
        .headers()["etag"]
        .clone();
    assert_ne!(
        json_etag.to_str().unwrap(),
        etag,
        "each representation has its own tag"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_same_idempotency_key_and_body_give_the_same_job_and_another_body_is_422() {
    let app = spawn_manual_app().await;
    let send = |body: Value| {
        app.client
            .post(app.url("/v1/jobs"))
            .header("idempotency-key", "order-42")
            .json(&body)
            .send()
    };
    let first = send(job(&[[1.0, 1.0]])).await.unwrap();
    assert_eq!(first.status(), 202);
    let first: Value = first.json().await.unwrap();
    // Same document with other key order and whitespace is the same body.
    let replay = send(json!({ "iterations": 2, "seed": 7, "tasks": [[1.0, 1.0]] }))
        .await
        .unwrap();
    assert_eq!(replay.status(), 202);
    assert_eq!(replay.headers()["idempotent-replayed"], "true");
    assert_eq!(replay.json::<Value>().await.unwrap()["id"], first["id"]);
    let other = send(job(&[[2.0, 1.0]])).await.unwrap();
    assert_eq!(other.status(), 422);
    let problem: Value = other.json().await.unwrap();
    assert_eq!(problem["type"], "urn:mmplan:problem:idempotency-key-reused");
    assert_eq!(app.job_count().await, 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_queued_job_cancels_at_once_and_is_never_run() {
    let app = spawn_manual_app().await;
    let id = app.submit_ok(&job(&[[1.0, 1.0]])).await;
    let r = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert_eq!(r.json::<Value>().await.unwrap()["state"], "cancelled");
    assert_eq!(
        app.worker.process_next_job().await.unwrap(),
        JobOutcome::Idle
    );
    let r = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 409);
    let r = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/plan")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 409);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_running_job_stops_within_an_iteration_of_a_cancel() {
    let app = spawn_app().await;
    let slow = json!({ "tasks": [[1.0, 1.0]], "iterations": 5000, "sleep_ms": 5 });
    let id = app.submit_ok(&slow).await;
    app.wait_for_running(&id).await;
    let r = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202);
    let done = app.wait_for_end(&id, Duration::from_secs(5)).await;
    assert_eq!(done["state"], "cancelled");
    assert_eq!(done["failure_reason"], "cancelled by request");
    // A job cancelled before its first progress report has no iteration yet.
    assert!(done["progress"]["iteration"].as_u64().unwrap_or(0) < 5000);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn job_lists_page_with_link_headers_and_filter_by_state_and_time() {
    let app = spawn_manual_app().await;
    let mut ids = Vec::new();
    for i in 0..7 {
        ids.push(app.submit_ok(&job(&[[i as f64, 1.0]])).await);
    }
    assert!(matches!(
        app.worker.process_next_job().await.unwrap(),
        JobOutcome::Succeeded(_)
    ));
    let mut seen = Vec::new();
    let mut next = Some(app.url("/v1/jobs?limit=3"));
    while let Some(url) = next {
        let r = app.client.get(&url).send().await.unwrap();
        next = r.headers().get("link").map(|l| {
            let l = l.to_str().unwrap();
            assert!(l.ends_with("; rel=\"next\""), "{l}");
            app.url(&l[1..l.find('>').unwrap()])
        });
        let page: Value = r.json().await.unwrap();
        assert_eq!(page["next_cursor"].is_string(), next.is_some());
        seen.extend(
            page["jobs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|j| j["id"].as_str().unwrap().to_owned()),
        );
    }
    ids.reverse();
    assert_eq!(seen, ids, "newest first, each job once");
    let done = app.get_json("/v1/jobs?status=succeeded").await;
    assert_eq!(done["jobs"].as_array().unwrap().len(), 1);
    assert_eq!(done["jobs"][0]["id"].as_str().unwrap(), ids[6]);
    let future = app
        .get_json("/v1/jobs?created_after=2999-01-01T00:00:00Z")
        .await;
    assert!(future["jobs"].as_array().unwrap().is_empty());
    let past = app
        .get_json("/v1/jobs?created_before=2999-01-01T00:00:00%2B01:00&limit=100")
        .await;
    assert_eq!(past["jobs"].as_array().unwrap().len(), 7);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_event_stream_reports_progress_until_the_job_ends() {
    let app = spawn_app().await;
    let body = json!({ "tasks": [[1.0, 1.0]], "iterations": 6, "sleep_ms": 60 });
    let id = app.submit_ok(&body).await;
    let mut r = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/events")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "text/event-stream");
    let mut text = String::new();
    let read = async {
        while let Some(chunk) = r.chunk().await.unwrap() {
            text.push_str(std::str::from_utf8(&chunk).unwrap());
        }
    };
    tokio::time::timeout(LONG, read)
        .await
        .expect("the stream ends with the job");
    let events: Vec<(&str, Value)> = text
        .split("\n\n")
        .filter_map(|block| {
            let name = block.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = block.lines().find_map(|l| l.strip_prefix("data: "))?;
            Some((name, serde_json::from_str(data).unwrap()))
        })
        .collect();
    let (last_name, last) = events.last().unwrap();
    assert_eq!(*last_name, "end");
    assert_eq!(last["state"], "succeeded");
    assert!(
        events
            .iter()
            .any(|(n, e)| *n == "status" && e["state"] == "running"),
        "{text}"
    );
    assert!(events.len() >= 3, "{text}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn energy_metrics_and_prometheus_reflect_finished_jobs() {
    let app = spawn_manual_app().await;
    app.submit_ok(&job(&[[3.0, 4.0]])).await;
    app.submit_ok(&job(&[[6.0, 8.0]])).await;
    app.worker.process_next_job().await.unwrap();
    let energy = app
        .get_json("/v1/metrics/energy?from=2000-01-01T00:00:00Z")
        .await;
    assert_eq!(energy["jobs"], 1);
    assert_eq!(energy["total_energy_j"], 5.0 * 45.0);
    assert_eq!(energy["mean_saving"], 0.5);
    let none = app
        .get_json("/v1/metrics/energy?to=2000-01-01T00:00:00Z")
        .await;
    assert_eq!(none["jobs"], 0);
    let text = app.get_text("/metrics").await;
    for needle in [
        "mmplan_jobs{state=\"succeeded\"} 1",
        "mmplan_jobs{state=\"queued\"} 1",
        "mmplan_queue_depth 1",
        "mmplan_job_duration_seconds_bucket",
        "mmplan_http_requests_total{method=\"POST\",route=\"/v1/jobs\",status=\"202\"}",
        "mmplan_http_request_duration_seconds_bucket",
        "mmplan_evaluations_total",
    ] {
        assert!(text.contains(needle), "missing {needle} in\n{text}");
    }
}
