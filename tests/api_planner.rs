//! The service with the real planning engine: thesis jobs submitted over HTTP, polled to the
//! end, downloaded as JSON and CSV and compared with the CLI's plan of the same job and seed.

use crate::common;

use common::spawn_planner_app;
use mmplan::cli::plan::{parse_job_with_overrides, plan_job_with_history};
use serde_json::Value;
use std::time::Duration;

fn case(n: u32, max_iterations: Option<u32>) -> Value {
    let path = format!(
        "{}/examples/thesis-case{n}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    if let Some(m) = max_iterations {
        doc["planner"]["max_iterations"] = m.into();
    }
    doc
}

async fn plan_over_http(doc: &Value) -> (Value, Value, String) {
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let trajectory = app.get_json(&format!("/v1/jobs/{id}/trajectory")).await;
    let csv = app
        .get_text(&format!("/v1/jobs/{id}/trajectory?format=csv"))
        .await;
    (plan, trajectory, csv)
}

fn check_against_cli(doc: &Value, plan: &Value, trajectory: &Value, csv: &str) {
    let job = parse_job_with_overrides(&doc.to_string(), None, None).unwrap();
    let (cli, _) = plan_job_with_history(&job).unwrap();
    // Same job and seed: the same plan, bit for bit.
    let e = &plan["energy"];
    assert_eq!(e["arm_j"].as_f64().unwrap(), cli.energy.arm_j);
    assert_eq!(e["platform_j"].as_f64().unwrap(), cli.energy.platform_j);
    assert_eq!(plan["wheel_path_m"].as_f64().unwrap(), cli.wheel_path_m);
    assert_eq!(
        plan["segments"].as_array().unwrap().len(),
        cli.segments.len()
    );
    // The trajectory download carries every sample, in JSON and CSV alike.
    let samples = trajectory["samples"].as_array().unwrap();
    assert_eq!(samples.len(), cli.samples.len());
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(
        rows.len(),
        cli.samples.len() + 1,
        "header plus one row per sample"
    );
    assert!(rows[0].starts_with("segment,time_s,"));
    let last = rows.last().unwrap().split(',').collect::<Vec<_>>();
    let s = cli.samples.last().unwrap();
    assert_eq!(last[1].parse::<f64>().unwrap(), s.t_s);
    assert_eq!(last[2].parse::<f64>().unwrap(), s.platform.x);
    assert_eq!(
        samples.last().unwrap()["q_rad"][2].as_f64().unwrap(),
        s.q[2]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thesis_case_1_with_the_benchmark_planner_matches_the_cli_plan() {
    let doc = case(1, None);
    let (plan, trajectory, csv) = plan_over_http(&doc).await;
    assert_eq!(plan["planner"], "benchmark");
    assert_eq!(plan["feasible"], true);
    check_against_cli(&doc, &plan, &trajectory, &csv);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn thesis_case_1_with_a_small_optimizer_budget_matches_the_cli_plan_and_saves_energy() {
    let mut doc = case(1, Some(30));
    doc["planner"]["kind"] = "optimized".into();
    let (plan, trajectory, csv) = plan_over_http(&doc).await;
    assert_eq!(plan["planner"], "optimized");
    assert!(plan["optimization"]["saving"].as_f64().unwrap() > 0.2);
    check_against_cli(&doc, &plan, &trajectory, &csv);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unreachable_task_and_too_many_tasks_are_rejected_with_the_field_and_nothing_is_stored()
{
    let app = spawn_planner_app(|c| c.max_tasks = 4).await;
    let mut doc = case(1, None);
    doc["tasks"][1]["position_m"] = serde_json::json!([0.0, 7.0, 0.7]);
    let r = app.submit(&doc).await;
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["errors"][0]["field"], "tasks[1].position_m", "{body}");
    let mut doc = case(1, None);
    let task = doc["tasks"][0].clone();
    doc["tasks"] = Value::Array(vec![task; 5]);
    let r = app.submit(&doc).await;
    assert_eq!(r.status(), 422);
    let body: Value = r.json().await.unwrap();
    assert!(
        body["errors"][0]["rule"]
            .as_str()
            .unwrap()
            .contains("at most 4"),
        "{body}"
    );
    assert_eq!(app.job_count().await, 0);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancelling_a_running_optimization_stops_it_within_an_iteration() {
    let app = spawn_planner_app(|_| {}).await;
    let mut doc = case(6, Some(100_000));
    doc["planner"]["time_budget_s"] = 600.into();
    let id = app.submit_ok(&doc).await;
    app.wait_for_running(&id).await;
    let r = app
        .client
        .post(app.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_success(), "{}", r.status());
    let end = app.wait_for_end(&id, Duration::from_secs(30)).await;
    assert_eq!(end["state"], "cancelled", "{end}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_task_that_no_stop_can_serve_fails_with_the_task_the_check_and_the_amount() {
    // A rack along the wall under the task: the platform cannot come within the arm's
    // reach of the task point without entering the rack's clearance.
    let mut doc = case(2, Some(20));
    doc["tasks"] = serde_json::json!([
        {"position_m": [0.0, 5.05, 0.7], "heading_rad": std::f64::consts::FRAC_PI_2}
    ]);
    doc["obstacles"] = serde_json::json!([
        {"center_m": [0.0, 4.5], "size_m": [2.0, 1.0, 0.6], "yaw_rad": 0.0}
    ]);
    let app = spawn_planner_app(|_| {}).await;
    let id = app.submit_ok(&doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "failed", "{end}");
    let failure = &end["failure"];
    assert_eq!(failure["type"], "no-feasible-stop", "{end}");
    assert_eq!(failure["task"], 0, "{end}");
    assert!(failure["check"].is_string(), "{end}");
    assert!(failure["amount"].as_f64().unwrap() > 0.0, "{end}");
    let detail = failure["detail"].as_str().unwrap();
    assert!(detail.starts_with("tasks[0]: "), "{detail}");
    assert_eq!(end["failure_reason"], format!("infeasible: {detail}"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_asking_for_the_energy_cycle_time_curve_serves_it_as_json_and_svg() {
    let app = spawn_planner_app(|_| {}).await;
    // Without the robot's limits the curve's fast end is no motion a drive can deliver.
    let mut doc = case(1, None);
    doc["planner"]["pareto_points"] = 5.into();
    let refused = app.submit(&doc).await;
    assert_eq!(refused.status(), 422);
    let body: Value = refused.json().await.unwrap();
    assert_eq!(body["errors"][0]["field"], "robot.limits", "{body}");
    let doc = crate::common::with_realistic_limits(doc);
    let id = app.submit_ok(&doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    let curve = app.get_json(&format!("/v1/jobs/{id}/pareto")).await;
    let points = curve["points"].as_array().unwrap();
    assert_eq!(points.len(), 5);
    let energies: Vec<f64> = points
        .iter()
        .map(|p| p["energy_j"].as_f64().unwrap())
        .collect();
    assert!(energies.windows(2).all(|w| w[1] <= w[0]), "{energies:?}");
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    assert_eq!(curve["plan_energy_j"], plan["pareto"]["plan_energy_j"]);
    let svg = app
        .get_text(&format!("/v1/jobs/{id}/plots/pareto.svg"))
        .await;
    assert!(svg.contains("<svg") && svg.contains("cycle time"), "{svg}");
    // A job that did not ask has neither.
    let plain = app.submit_ok(&case(1, None)).await;
    app.wait_for_end(&plain, Duration::from_secs(120)).await;
    for path in ["pareto", "plots/pareto.svg"] {
        let r = app
            .client
            .get(app.url(&format!("/v1/jobs/{plain}/{path}")))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 404, "{path}");
        let body: Value = r.json().await.unwrap();
        assert!(
            body["detail"]
                .as_str()
                .unwrap()
                .contains("planner.pareto_points"),
            "{body}"
        );
    }
}
