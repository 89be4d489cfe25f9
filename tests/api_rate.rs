//! The trajectory at a controller's rate and the continuous motion over real HTTP: a thesis
//! job planned by the real engine, downloaded with `?rate_hz=` in every format and compared
//! with the CLI's plan of the same job evaluated at the same rate.

use crate::common;

use common::spawn_planner_app;
use mmplan::cli::plan::{parse_job_with_overrides, plan_job};
use mmplan::planning::{SampleRate, sample_at_rate};
use mmplan::trajectory::MotionSegment;
use serde_json::Value;
use std::time::Duration;

fn case1() -> Value {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_trajectory_at_a_rate_is_the_motion_sampled_every_1_over_r_in_every_format() {
    let app = spawn_planner_app(|_| {}).await;
    let doc = case1();
    let id = app.submit_ok(&doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let job = parse_job_with_overrides(&doc.to_string(), None, None).unwrap();
    let cli = plan_job(&job).unwrap();
    let expected = sample_at_rate(job.robot(), &cli, SampleRate::new(50.0).unwrap()).unwrap();

    // JSON: the CLI's plan evaluated at 50 Hz, bit for bit.
    let table = app
        .get_json(&format!("/v1/jobs/{id}/trajectory?rate_hz=50"))
        .await;
    let samples = table["samples"].as_array().unwrap();
    assert_eq!(samples.len(), expected.len());
    for (k, (got, want)) in samples.iter().zip(&expected).enumerate() {
        assert_eq!(got["time_s"].as_f64().unwrap(), want.t_s, "sample {k}");
        assert_eq!(got["q_rad"][1].as_f64().unwrap(), want.q[1], "sample {k}");
        assert_eq!(
            got["platform_velocity_world"][0].as_f64().unwrap(),
            want.platform_velocity.x
        );
        assert_eq!(
            got["power_platform_w"].as_f64().unwrap(),
            want.power_platform_w
        );
    }
    assert_eq!(expected.last().unwrap().t_s, cli.duration_s);
    assert_eq!(expected[1].t_s, 1.0 / 50.0);

    // CSV: a header and one row per sample; ROS: time_from_start of the last point is the end.
    let csv = app
        .get_text(&format!("/v1/jobs/{id}/trajectory?rate_hz=50&format=csv"))
        .await;
    assert_eq!(csv.lines().count(), expected.len() + 1);
    let ros = app
        .get_json(&format!("/v1/jobs/{id}/trajectory?format=ros&rate_hz=50.0"))
        .await;
    let points = ros["arm"]["points"].as_array().unwrap();
    assert_eq!(points.len(), expected.len());
    let t_end = &points.last().unwrap()["time_from_start"];
    let end_s = t_end["sec"].as_f64().unwrap() + t_end["nanosec"].as_f64().unwrap() * 1e-9;
    assert!((end_s - cli.duration_s).abs() < 1e-9, "{t_end}");
    assert_eq!(points[1]["time_from_start"]["nanosec"], 20_000_000);

    // Without rate_hz the stored samples, as before.
    let stored = app.get_json(&format!("/v1/jobs/{id}/trajectory")).await;
    assert_eq!(
        stored["samples"].as_array().unwrap().len(),
        cli.samples.len()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rate_downloads_are_cached_per_rate_and_a_bad_rate_is_a_problem_naming_rate_hz() {
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(&case1()).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let get = |query: &str| {
        let url = app.url(&format!("/v1/jobs/{id}/trajectory{query}"));
        app.client.get(url).send()
    };
    let tag = |r: &reqwest::Response| r.headers()["etag"].to_str().unwrap().to_owned();
    let at_50 = get("?rate_hz=50").await.unwrap();
    assert_eq!(at_50.status(), 200);
    let (t50, t50_real, t100, stored) = (
        tag(&at_50),
        tag(&get("?rate_hz=50.0").await.unwrap()),
        tag(&get("?rate_hz=100").await.unwrap()),
        tag(&get("").await.unwrap()),
    );
    assert_eq!(t50, t50_real, "one rate, one representation");
    assert_ne!(t50, t100);
    assert_ne!(t50, stored);
    let again = app
        .client
        .get(app.url(&format!("/v1/jobs/{id}/trajectory?rate_hz=50")))
        .header("if-none-match", &t50)
        .send()
        .await
        .unwrap();
    assert_eq!(again.status(), 304);

    for (query, status) in [
        ("?rate_hz=fast", 400),
        ("?rate_hz=", 400),
        ("?rate_hz=0", 422),
        ("?rate_hz=0.5", 422),
        ("?rate_hz=1000.001", 422),
        ("?rate_hz=-3", 422),
        ("?rate_hz=inf", 422),
    ] {
        let r = get(query).await.unwrap();
        assert_eq!(r.status(), status, "{query}");
        assert_eq!(r.headers()["content-type"], "application/problem+json");
        let body: Value = r.json().await.unwrap();
        let text = body.to_string();
        assert!(text.contains("rate_hz"), "{query}: {body}");
        assert!(text.contains("1 to 1000"), "{query}: {body}");
        if status == 422 {
            assert_eq!(body["errors"][0]["field"], "rate_hz", "{body}");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_motion_download_is_the_continuous_form_and_the_plan_body_leaves_it_out() {
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(&case1()).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    assert!(plan.get("motion").is_none(), "the plan body stays small");
    let motion = app.get_json(&format!("/v1/jobs/{id}/motion")).await;
    assert_eq!(motion["duration_s"], plan["duration_s"]);
    let segments: Vec<MotionSegment> = serde_json::from_value(motion["segments"].clone()).unwrap();
    let summaries = plan["segments"].as_array().unwrap();
    assert_eq!(segments.len(), summaries.len());
    for (k, (form, summary)) in segments.iter().zip(summaries).enumerate() {
        assert_eq!(
            form.start_s,
            summary["start_s"].as_f64().unwrap(),
            "segment {k}"
        );
        assert_eq!(form.duration_s, summary["duration_s"].as_f64().unwrap());
        assert_eq!(serde_json::to_value(form.kind).unwrap(), summary["kind"]);
        form.segment(k).unwrap();
    }
}
