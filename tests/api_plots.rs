//! Plots and the VDA 5050 order of jobs planned by the real engine, over HTTP: SVGs that
//! parse and show what the plan holds (a footprint per stop, benchmark vs optimized energy),
//! ETag/304, 404/409 like `/plan`, the owner check, and the
//! order's required fields, graph size and query parameters.

use crate::common;
use crate::vda5050_schema;

use common::auth::{ALICE, BOB, READER, TestToken, inline_tokens};
use common::{TestApp, spawn_app_with_engine, spawn_planner_app};
use mmplan::runner::planner_engine::PlannerEngine;
use serde_json::Value;
use std::sync::Arc;
use std::time::Duration;

fn case1(kind: &str, max_iterations: u32) -> Value {
    let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = kind.into();
    doc["planner"]["max_iterations"] = max_iterations.into();
    doc
}

async fn succeeded(app: &TestApp, doc: &Value) -> String {
    let id = app.submit_ok(doc).await;
    let end = app.wait_for_end(&id, Duration::from_secs(120)).await;
    assert_eq!(end["state"], "succeeded", "{end}");
    id
}

async fn get(app: &TestApp, path: &str) -> reqwest::Response {
    app.client.get(app.url(path)).send().await.unwrap()
}

/// The body of a problem answer with `status`.
async fn problem(r: reqwest::Response, status: u16) -> Value {
    assert_eq!(r.status(), status, "{:?}", r.url().path());
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    r.json().await.unwrap()
}

/// `GET path` as an SVG: 200, image/svg+xml, well-formed XML; returns the text.
async fn svg(app: &TestApp, path: &str) -> String {
    let r = get(app, path).await;
    assert_eq!(r.status(), 200, "GET {path}");
    assert_eq!(r.headers()["content-type"], "image/svg+xml");
    let text = r.text().await.unwrap();
    let doc = roxmltree::Document::parse(&text).expect("the plot is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(!text.contains("NaN"));
    text
}

fn texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_owned()))
        .collect()
}

/// Filled platform footprints: the stops' polygons, drawn translucent in the footprint colour.
fn footprints(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polygon"))
        .filter(|n| n.attribute("fill") == Some("#282828"))
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_benchmark_job_has_a_top_view_with_a_footprint_per_stop_and_an_energy_plot_but_no_convergence_plot()
 {
    let app = spawn_planner_app(|_| {}).await;
    let id = succeeded(&app, &case1("benchmark", 400)).await;
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let stops = plan["stops"].as_array().unwrap().len();
    assert!(stops >= 1);

    let top = svg(&app, &format!("/v1/jobs/{id}/plots/top-view.svg")).await;
    assert_eq!(footprints(&top), stops, "one filled footprint per stop");
    let labels = texts(&top);
    for k in 1..=stops {
        assert!(
            labels.contains(&k.to_string()),
            "stop {k} is labelled: {labels:?}"
        );
    }
    assert!(labels.iter().any(|t| t == "start"));

    let energy = svg(&app, &format!("/v1/jobs/{id}/plots/energy.svg")).await;
    let labels = texts(&energy).join(" | ");
    assert!(
        labels.contains("benchmark") && !labels.contains("optimized"),
        "{labels}"
    );

    let none = problem(
        get(&app, &format!("/v1/jobs/{id}/plots/convergence.svg")).await,
        404,
    )
    .await;
    assert!(
        none["detail"]
            .as_str()
            .unwrap()
            .contains("no optimization ran"),
        "{none}"
    );
    for name in ["plan-model.json", "top-view.png", "top-view.svg.error"] {
        let body = problem(get(&app, &format!("/v1/jobs/{id}/plots/{name}")).await, 404).await;
        assert!(body["detail"].as_str().unwrap().contains(name), "{body}");
    }
    problem(
        get(&app, "/v1/jobs/not-a-job/plots/top-view.svg").await,
        400,
    )
    .await;
    let unknown = "0190a1b2-0000-7000-8000-000000000000";
    problem(
        get(&app, &format!("/v1/jobs/{unknown}/plots/top-view.svg")).await,
        404,
    )
    .await;
}

/// Dashed polylines (stated limits and the legend's "stated limit" swatch).
fn dashed(svg: &str) -> usize {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-dasharray").is_some())
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_motion_plot_draws_the_limits_the_robot_document_states_and_names_the_others() {
    let app = spawn_planner_app(|_| {}).await;
    let unbounded = succeeded(&app, &case1("benchmark", 400)).await;
    let mut doc = case1("benchmark", 400);
    let robot = mmplan::robot::RobotSpec {
        limits: mmplan::robot::MotionLimitsSpec {
            platform_speed_m_s: Some(3.0),
            joint_velocity_rad_s: Some(vec![6.0, 6.0, 6.0, 8.0, 8.0, 8.0]),
            ..Default::default()
        },
        ..mmplan::robot::RobotSpec::vincitech()
    };
    doc["robot"] = serde_json::to_value(robot).unwrap();
    let limited = succeeded(&app, &doc).await;

    let plot = svg(&app, &format!("/v1/jobs/{unbounded}/plots/motion.svg")).await;
    assert_eq!(dashed(&plot), 0, "no limit line without stated limits");
    let labels = texts(&plot);
    let none = labels.iter().filter(|t| t.ends_with("no limit stated"));
    assert_eq!(none.count(), 10, "{labels:?}");

    let plot = svg(&app, &format!("/v1/jobs/{limited}/plots/motion.svg")).await;
    // ± per joint, the speed limit, and the legend's swatch.
    assert_eq!(dashed(&plot), 2 * 6 + 1 + 1);
    let labels = texts(&plot).join(" | ");
    for label in [
        "joint 1: ±6 rad/s",
        "joint 6: ±8 rad/s",
        "platform speed: ≤ 3 m/s",
        "yaw rate: no limit stated",
        "platform acceleration: no limit stated",
        "time [s]",
    ] {
        assert!(labels.contains(label), "{label} in {labels}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_plot_has_a_strong_etag_and_answers_304_when_it_matches_in_either_coding() {
    let app = spawn_planner_app(|_| {}).await;
    let id = succeeded(&app, &case1("benchmark", 400)).await;
    let url = app.url(&format!("/v1/jobs/{id}/plots/top-view.svg"));
    for coding in ["identity", "gzip"] {
        let first = app
            .client
            .get(&url)
            .header("accept-encoding", coding)
            .send()
            .await
            .unwrap();
        assert_eq!(first.status(), 200);
        let etag = first.headers()["etag"].to_str().unwrap().to_owned();
        assert!(etag.starts_with('"') && !etag.starts_with("W/"), "{etag}");
        let again = app
            .client
            .get(&url)
            .header("accept-encoding", coding)
            .header("if-none-match", &etag)
            .send()
            .await
            .unwrap();
        assert_eq!(again.status(), 304, "{coding}");
        assert_eq!(again.headers()["etag"], etag.as_str());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_optimizer_job_compares_its_energy_with_the_benchmark_and_has_a_convergence_plot() {
    let app = spawn_planner_app(|_| {}).await;
    let id = succeeded(&app, &case1("optimized", 10)).await;
    let energy = svg(&app, &format!("/v1/jobs/{id}/plots/energy.svg")).await;
    let labels = texts(&energy).join(" | ");
    assert!(
        labels.contains("benchmark") && labels.contains("optimized"),
        "{labels}"
    );
    let convergence = svg(&app, &format!("/v1/jobs/{id}/plots/convergence.svg")).await;
    assert!(!texts(&convergence).join(" ").contains("no data"));
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let top = svg(&app, &format!("/v1/jobs/{id}/plots/top-view.svg")).await;
    assert_eq!(footprints(&top), plan["stops"].as_array().unwrap().len());
    // Every link of the finished job's resource answers (cancel is a POST).
    let job = app.get_json(&format!("/v1/jobs/{id}")).await;
    let links = job["links"].as_object().unwrap();
    assert_eq!(links.len(), 11, "{links:?}");
    for (name, href) in links {
        if name == "cancel" || name == "events" {
            continue;
        }
        let r = get(&app, href.as_str().unwrap()).await;
        assert_eq!(r.status(), 200, "link {name}: {href}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plots_and_the_order_of_a_job_that_has_not_finished_answer_409() {
    let app = spawn_planner_app(|c| c.concurrent_jobs = Some(0)).await;
    let id = app.submit_ok(&case1("benchmark", 400)).await;
    for path in ["plots/top-view.svg", "plots/energy.svg", "vda5050"] {
        let body = problem(get(&app, &format!("/v1/jobs/{id}/{path}")).await, 409).await;
        assert!(
            body["detail"].as_str().unwrap().contains("queued"),
            "{body}"
        );
    }
}

fn platform_moves(plan: &Value) -> usize {
    plan["segments"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["kind"] == "platform_move")
        .count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_order_has_every_required_field_a_node_per_stop_and_an_edge_per_platform_move() {
    let app = spawn_planner_app(|_| {}).await;
    let id = succeeded(&app, &case1("benchmark", 400)).await;
    let plan = app.get_json(&format!("/v1/jobs/{id}/plan")).await;
    let r = get(&app, &format!("/v1/jobs/{id}/vda5050")).await;
    assert_eq!(r.status(), 200);
    assert_eq!(r.headers()["content-type"], "application/json");
    assert_eq!(r.headers()["cache-control"], "no-store");
    assert!(r.headers().get("etag").is_none());
    let order: Value = r.json().await.unwrap();
    vda5050_schema::check_order(&order);
    let openapi: Value = serde_json::from_str(include_str!("../openapi/openapi.json")).unwrap();
    let documented = serde_json::json!({ "$ref": "#/components/schemas/Vda5050Order" });
    common::schema::validate(&order, &documented, &openapi, "$").unwrap();
    assert_eq!(order["orderId"], id.as_str());
    assert_eq!(order["orderUpdateId"], 0);
    assert_eq!(order["version"], "2.0.0");
    assert_eq!(order["manufacturer"], "mmplan");
    assert_eq!(order["serialNumber"], "mm-1");
    let moves = platform_moves(&plan);
    assert!(moves >= 1);
    assert_eq!(order["edges"].as_array().unwrap().len(), moves);
    assert_eq!(order["nodes"].as_array().unwrap().len(), moves + 1);
    let arm_actions: usize = order["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["actions"].as_array().unwrap().len())
        .sum();
    assert_eq!(
        arm_actions,
        plan["segments"].as_array().unwrap().len() - moves,
        "one arm action per arm segment"
    );
    for node in order["nodes"].as_array().unwrap() {
        assert_eq!(node["nodePosition"]["mapId"], "workspace");
        assert_eq!(node["nodePosition"]["allowedDeviationXY"], 0.01);
    }

    // Query parameters set the header fields and the tolerance; every order is new.
    let path = format!(
        "/v1/jobs/{id}/vda5050?manufacturer=Acme%20Robotics&serialNumber=MM-7.a:1_b&mapId=hall-3&allowedDeviationXY=0.05&allowedDeviationTheta=0.1"
    );
    let second = app.get_json(&path).await;
    vda5050_schema::check_order(&second);
    assert_eq!(second["manufacturer"], "Acme Robotics");
    assert_eq!(second["serialNumber"], "MM-7.a:1_b");
    let node = &second["nodes"][0]["nodePosition"];
    assert_eq!(node["mapId"], "hall-3");
    assert_eq!(node["allowedDeviationXY"], 0.05);
    assert_eq!(node["allowedDeviationTheta"], 0.1);
    assert!(second["headerId"].as_u64().unwrap() > order["headerId"].as_u64().unwrap());
    assert!(second["timestamp"].as_str().unwrap() >= order["timestamp"].as_str().unwrap());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_order_parameter_is_refused_naming_it() {
    let app = spawn_planner_app(|_| {}).await;
    let id = succeeded(&app, &case1("benchmark", 400)).await;
    for (query, field) in [
        ("serialNumber=robot%201", "serialNumber"),
        ("manufacturer=%20%20", "manufacturer"),
        ("mapId=", "mapId"),
        ("allowedDeviationXY=-1", "allowedDeviationXY"),
        ("allowedDeviationXY=1e-9", "allowedDeviationXY"),
        ("allowedDeviationTheta=NaN", "allowedDeviationTheta"),
    ] {
        let body = problem(
            get(&app, &format!("/v1/jobs/{id}/vda5050?{query}")).await,
            422,
        )
        .await;
        assert_eq!(body["errors"][0]["field"], field, "{query}: {body}");
    }
    for (query, name) in [
        ("allowedDeviationXY=wide", "allowedDeviationXY"),
        ("serial=MM-1", "serial"),
    ] {
        let body = problem(
            get(&app, &format!("/v1/jobs/{id}/vda5050?{query}")).await,
            400,
        )
        .await;
        assert!(
            body["detail"].as_str().unwrap().contains(name),
            "{query}: {body}"
        );
    }
}

async fn spawn_planner_app_with_tokens(tokens: &[TestToken]) -> TestApp {
    let inline = inline_tokens(tokens);
    spawn_app_with_engine(
        |c| {
            Arc::new(
                PlannerEngine::new(c.job_limits())
                    .with_reach_maps(crate::shared_maps::maps().clone()),
            )
        },
        move |c| {
            c.auth = mmplan::auth::AuthMode::Required;
            c.tokens = Some(inline);
            c.max_body_bytes = 1024 * 1024;
        },
    )
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_submit_token_sees_the_plots_and_order_of_its_own_jobs_only() {
    let app = spawn_planner_app_with_tokens(&[ALICE, BOB, READER]).await;
    let id = app.submit_ok_as(&ALICE, &case1("benchmark", 400)).await;
    let started = std::time::Instant::now();
    loop {
        let r = app.get_as(&ALICE, &format!("/v1/jobs/{id}")).await;
        let job: Value = r.json().await.unwrap();
        if job["state"] == "succeeded" {
            break;
        }
        assert!(
            ["queued", "running"].contains(&job["state"].as_str().unwrap()),
            "{job}"
        );
        assert!(started.elapsed() < Duration::from_secs(120), "{job}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    for path in ["plots/top-view.svg", "vda5050"] {
        let path = format!("/v1/jobs/{id}/{path}");
        assert_eq!(app.get_as(&ALICE, &path).await.status(), 200, "{path}");
        assert_eq!(app.get_as(&READER, &path).await.status(), 200, "{path}");
        problem(app.get_as(&BOB, &path).await, 404).await;
        problem(get(&app, &path).await, 401).await;
    }
}
