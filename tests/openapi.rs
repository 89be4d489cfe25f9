//! `openapi/openapi.json` is the document generated from the types (`MMPLAN_WRITE_OPENAPI=1
//! cargo test --test suite openapi::` rewrites it), lists exactly the router's routes, declares the
//! validation limits of the job document, and live responses (status, media type, body, each
//! event of the event stream) match what it documents. The plan and history bodies of real
//! plans are checked against their schemas by a complete JSON Schema 2020-12 validator.

use crate::common;

use common::schema::validate;
use common::{TestApp, job, spawn_manual_app};
use serde_json::{Value, json};

fn document() -> Value {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .expect("openapi/openapi.json exists");
    serde_json::from_str(&text).expect("the OpenAPI document is JSON")
}

#[test]
fn the_checked_in_document_is_the_generated_one() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");
    let generated = mmplan::http::openapi_document_text();
    if std::env::var_os("MMPLAN_WRITE_OPENAPI").is_some() {
        std::fs::write(path, &generated).unwrap();
    }
    let checked_in = std::fs::read_to_string(path).unwrap();
    assert!(
        checked_in == generated,
        "openapi/openapi.json is not the document generated from the types; \
         run MMPLAN_WRITE_OPENAPI=1 cargo test --test suite openapi:: and commit the file"
    );
}

/// Every `$ref` of the document resolves.
#[test]
fn every_reference_resolves() {
    fn walk(v: &Value, doc: &Value, at: &str) {
        match v {
            Value::Object(map) => {
                if let Some(Value::String(r)) = map.get("$ref") {
                    let pointer = r.strip_prefix('#').expect("local reference");
                    assert!(doc.pointer(pointer).is_some(), "{at}: dangling {r}");
                }
                for (k, sub) in map {
                    walk(sub, doc, &format!("{at}/{k}"));
                }
            }
            Value::Array(items) => items.iter().for_each(|i| walk(i, doc, at)),
            _ => {}
        }
    }
    let doc = document();
    walk(&doc, &doc, "#");
}

/// The ranges and defaults the document gives the job document are the ones it is
/// validated with.
#[test]
fn the_job_document_declares_its_validation_limits_and_defaults() {
    use mmplan::job::*;
    let doc = document();
    let schema = |name: &str| doc["components"]["schemas"][name].clone();
    let planner = schema("PlannerOptionsDoc");
    let p = |field: &str, key: &str| planner["properties"][field][key].clone();
    let n = |field: &str, key: &str| p(field, key).as_f64().unwrap_or(f64::NAN);
    assert_eq!(n("time_budget_s", "maximum"), MAX_TIME_BUDGET_S);
    assert_eq!(n("time_budget_s", "exclusiveMinimum"), 0.0);
    assert_eq!(
        n("samples_per_segment", "minimum"),
        *SAMPLES_PER_SEGMENT.start() as f64
    );
    assert_eq!(
        n("samples_per_segment", "maximum"),
        *SAMPLES_PER_SEGMENT.end() as f64
    );
    assert_eq!(
        n("max_iterations", "minimum"),
        *MAX_ITERATIONS.start() as f64
    );
    assert_eq!(n("max_iterations", "maximum"), *MAX_ITERATIONS.end() as f64);
    assert_eq!(n("clearance_m", "maximum"), MAX_CLEARANCE_M);
    assert_eq!(n("singularity_margin", "maximum"), 1.0);
    let defaults = serde_json::to_value(PlannerOptionsDoc::default()).unwrap();
    for (field, value) in defaults.as_object().unwrap() {
        assert_eq!(&p(field, "default"), value, "planner.{field} default");
    }
    assert_eq!(planner["additionalProperties"], json!(false));
    assert!(
        planner.get("required").is_none(),
        "every planner option may be omitted"
    );
    let job = schema("JobDocument");
    assert_eq!(job["additionalProperties"], json!(false));
    assert_eq!(job["properties"]["tasks"]["maxItems"], json!(MAX_TASKS));
    assert_eq!(job["properties"]["tasks"]["minItems"], json!(1));
    assert_eq!(
        job["properties"]["obstacles"]["maxItems"],
        json!(MAX_OBSTACLES)
    );
    let task = schema("TaskDoc");
    assert_eq!(
        task["properties"]["approach_distance_m"]["maximum"].as_f64(),
        Some(MAX_APPROACH_DISTANCE_M)
    );
    assert_eq!(
        task["properties"]["approach_distance_m"]["default"],
        json!(DEFAULT_APPROACH_DISTANCE_M)
    );
    assert_eq!(
        schema("WorkspaceDoc")["properties"]["wall_thickness_m"]["default"],
        json!(DEFAULT_WALL_THICKNESS_M)
    );
    for name in [
        "JobDocument",
        "WorkspaceDoc",
        "ObstacleDoc",
        "StartDoc",
        "EndDoc",
        "TaskDoc",
        "PlannerOptionsDoc",
        "RobotSpec",
        "PlatformSpec",
        "DhRowSpec",
        "LinkSpec",
        "JointLimitSpec",
    ] {
        assert_eq!(schema(name)["additionalProperties"], json!(false), "{name}");
        assert!(
            schema(name)["properties"]
                .as_object()
                .unwrap()
                .values()
                .all(|p| p.get("description").is_some()
                    || p.get("$ref").is_some()
                    || p.get("oneOf").is_some()),
            "{name}: every field is described"
        );
    }
}

/// The example job of the document is accepted as it stands.
#[test]
fn the_example_job_is_valid() {
    let doc = document();
    let example =
        &doc["paths"]["/v1/jobs"]["post"]["requestBody"]["content"]["application/json"]["example"];
    let schema = json!({ "$ref": "#/components/schemas/JobDocument" });
    validate(example, &schema, &doc, "$").unwrap();
    mmplan::job::Job::from_json_str(&example.to_string(), &mmplan::job::JobLimits::default())
        .unwrap();
}

#[test]
fn the_document_lists_every_route_and_no_other() {
    let doc = document();
    assert_eq!(doc["openapi"], "3.1.0");
    let routes = mmplan::http::route_table();
    for (method, path) in &routes {
        let op = &doc["paths"][path][method.to_lowercase()];
        assert!(op.is_object(), "{method} {path} is not documented");
        assert!(
            op["responses"].is_object(),
            "{method} {path} has no responses"
        );
    }
    let documented: Vec<(String, String)> = doc["paths"]
        .as_object()
        .unwrap()
        .iter()
        .flat_map(|(p, ops)| {
            ops.as_object()
                .unwrap()
                .keys()
                .map(move |m| (m.to_uppercase(), p.clone()))
        })
        .collect();
    for (method, path) in &documented {
        assert!(
            routes.iter().any(|(m, p)| m == method && p == path),
            "{method} {path} is documented but not served"
        );
    }
    assert_eq!(documented.len(), routes.len());
}

/// Every `description`, `summary` and `title` of the document.
fn texts(v: &Value, at: &str, out: &mut Vec<(String, String)>) {
    match v {
        Value::Object(map) => {
            for (k, sub) in map {
                let here = format!("{at}/{k}");
                match sub {
                    Value::String(text)
                        if ["description", "summary", "title"].contains(&k.as_str()) =>
                    {
                        out.push((here, text.clone()));
                    }
                    _ => texts(sub, &here, out),
                }
            }
        }
        Value::Array(items) => {
            for (i, sub) in items.iter().enumerate() {
                texts(sub, &format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
}

/// The descriptions speak of the API: no intra-doc link (`` [`Name`] ``) and no Rust path
/// (`Type::item`, `crate::…`) of the code they were written in.
#[test]
fn descriptions_name_no_rust_items() {
    let mut all = Vec::new();
    texts(&document(), "#", &mut all);
    assert!(all.len() > 100, "{}", all.len());
    let rusty: Vec<_> = all
        .iter()
        .filter(|(_, text)| {
            text.contains("::")
                || text
                    .split("[`")
                    .skip(1)
                    .any(|rest| rest.split_once("`]").is_some())
        })
        .collect();
    assert!(rusty.is_empty(), "descriptions with Rust items: {rusty:#?}");
}

/// The document is OpenAPI 3.1.0 throughout: no keyword of a later version (3.2's
/// `itemSchema`, `itemEncoding`, `prefixEncoding`, `$self`, `additionalOperations`, the
/// `querystring` parameter location), and a media type holds only what 3.1 allows (3.2 also
/// gives it a `description`).
#[test]
fn the_document_uses_only_openapi_3_1_keywords() {
    /// `field_names`: the keys of `v` are the fields of a schema's `properties`.
    fn walk(v: &Value, at: &str, field_names: bool) {
        const LATER: [&str; 5] = [
            "itemSchema",
            "itemEncoding",
            "prefixEncoding",
            "$self",
            "additionalOperations",
        ];
        match v {
            Value::Object(map) => {
                for (k, sub) in map {
                    assert!(
                        field_names || !LATER.contains(&k.as_str()),
                        "{at}/{k}: not OpenAPI 3.1"
                    );
                    assert!(
                        field_names || k != "in" || sub != "querystring",
                        "{at}: not OpenAPI 3.1"
                    );
                    let fields = !field_names && k == "properties";
                    walk(sub, &format!("{at}/{k}"), fields);
                }
            }
            Value::Array(items) => items.iter().for_each(|i| walk(i, at, false)),
            _ => {}
        }
    }
    let doc = document();
    assert_eq!(doc["openapi"], "3.1.0");
    walk(&doc, "#", false);
    let mut media_types = 0;
    for (path, ops) in doc["paths"].as_object().unwrap() {
        for (method, op) in ops.as_object().unwrap() {
            let bodies = op["responses"]
                .as_object()
                .unwrap()
                .values()
                .chain(op.get("requestBody"));
            for body in bodies {
                for (media, object) in body["content"].as_object().into_iter().flatten() {
                    for key in object.as_object().unwrap().keys() {
                        assert!(
                            ["schema", "example", "examples", "encoding"].contains(&key.as_str())
                                || key.starts_with("x-"),
                            "{method} {path} {media}: `{key}` is not a field of a 3.1 media type"
                        );
                    }
                    media_types += 1;
                }
            }
        }
    }
    assert!(media_types > 50, "{media_types}");
}

/// No schema is an externally tagged enum (`{"Variant": {…}}`: an object of one required
/// property that is itself an object), a form generated clients cannot tell apart from its
/// variants; enums with data are tagged by a field of their own.
#[test]
fn no_schema_is_an_externally_tagged_enum() {
    let doc = document();
    fn walk(v: &Value, at: &str) {
        match v {
            Value::Object(map) => {
                for key in ["oneOf", "anyOf"] {
                    for (i, alt) in map
                        .get(key)
                        .and_then(Value::as_array)
                        .into_iter()
                        .flatten()
                        .enumerate()
                    {
                        let Some(props) = alt["properties"].as_object() else {
                            continue;
                        };
                        let external = props.len() == 1
                            && alt["required"].as_array().is_some_and(|r| r.len() == 1)
                            && props
                                .values()
                                .all(|p| p.get("properties").is_some() || p["type"] == "object");
                        assert!(!external, "{at}/{key}/{i} is externally tagged: {alt}");
                    }
                }
                for (k, sub) in map {
                    walk(sub, &format!("{at}/{k}"));
                }
            }
            Value::Array(items) => items.iter().for_each(|i| walk(i, at)),
            _ => {}
        }
    }
    walk(&doc["components"]["schemas"], "#/components/schemas");
}

/// Check `response` against the document for `method template`; returns the JSON body.
async fn conforms(doc: &Value, method: &str, template: &str, response: reqwest::Response) -> Value {
    let status = response.status().as_u16().to_string();
    let spec = &doc["paths"][template][method]["responses"][&status];
    assert!(
        spec.is_object(),
        "{method} {template} answered {status}, which is not documented"
    );
    let media = response.headers().get("content-type").map(|v| {
        v.to_str()
            .unwrap()
            .split(';')
            .next()
            .unwrap()
            .trim()
            .to_owned()
    });
    let bytes = response.bytes().await.unwrap();
    let Some(media) = media else {
        assert!(
            bytes.is_empty(),
            "{method} {template} {status}: body without a media type"
        );
        return Value::Null;
    };
    let content = &spec["content"][&media];
    assert!(
        content.is_object(),
        "{method} {template} {status}: {media} not documented"
    );
    if media == "text/event-stream" {
        assert_eq!(content["schema"]["type"], "string");
        events_conform(doc, &content["x-item-schema"], &bytes, method, template);
        return Value::Null;
    }
    if !(media.ends_with("json")) {
        return Value::Null;
    }
    let body: Value = serde_json::from_slice(&bytes).unwrap();
    if let Err(e) = validate(&body, &content["schema"], doc, "$") {
        panic!("{method} {template} {status}: {e}\n{body}");
    }
    body
}

/// Each event of an event stream matches the item schema (`x-item-schema` of the media type),
/// its `data` the schema of its content (`contentMediaType`/`contentSchema`).
fn events_conform(doc: &Value, item: &Value, bytes: &[u8], method: &str, template: &str) {
    let text = std::str::from_utf8(bytes).unwrap();
    let mut events = 0;
    for block in text.split("\n\n").filter(|b| !b.trim().is_empty()) {
        let mut event = serde_json::Map::new();
        let mut data = Vec::new();
        for line in block.lines().filter(|l| !l.starts_with(':')) {
            let (field, value) = line.split_once(':').unwrap_or((line, ""));
            let value = value.strip_prefix(' ').unwrap_or(value);
            match field {
                "data" => data.push(value),
                "event" | "id" => {
                    event.insert(field.into(), json!(value));
                }
                _ => {}
            }
        }
        if data.is_empty() {
            continue;
        }
        event.insert("data".into(), json!(data.join("\n")));
        let event = Value::Object(event);
        validate(&event, item, doc, "$").unwrap_or_else(|e| panic!("{method} {template}: {e}"));
        let variant = resolve(doc, item)["oneOf"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| resolve(doc, v))
            .find(|v| v["properties"]["event"]["const"] == event["event"])
            .unwrap();
        if let Some(content) = variant["properties"]["data"].get("contentSchema") {
            let parsed: Value = serde_json::from_str(event["data"].as_str().unwrap()).unwrap();
            validate(&parsed, content, doc, "$.data")
                .unwrap_or_else(|e| panic!("{method} {template}: {e}\n{parsed}"));
        }
        events += 1;
    }
    assert!(events > 0, "{method} {template}: no event");
}

/// The schema `schema` names with its `$ref`, or itself.
fn resolve<'a>(doc: &'a Value, schema: &'a Value) -> &'a Value {
    match schema["$ref"].as_str() {
        Some(r) => doc.pointer(r.strip_prefix('#').unwrap()).unwrap(),
        None => schema,
    }
}

async fn call(app: &TestApp, method: &str, path: &str) -> reqwest::Response {
    let m = reqwest::Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
    app.client.request(m, app.url(path)).send().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn responses_validate_against_the_documented_schemas() {
    let doc = document();
    let app = spawn_manual_app().await;
    let created = conforms(
        &doc,
        "post",
        "/v1/jobs",
        app.submit(&job(&[[1.0, 2.0]])).await,
    )
    .await;
    let id = created["id"].as_str().unwrap().to_owned();
    conforms(
        &doc,
        "post",
        "/v1/jobs",
        app.submit(&json!({ "tasks": [] })).await,
    )
    .await;
    let other = app.submit_ok(&job(&[[2.0, 2.0]])).await;
    for (method, template, path) in [
        ("get", "/v1/jobs/{id}/plan", format!("/v1/jobs/{id}/plan")),
        ("get", "/v1/jobs/{id}", format!("/v1/jobs/{id}")),
        ("get", "/v1/jobs/{id}", "/v1/jobs/nope".to_owned()),
        ("get", "/v1/jobs", "/v1/jobs?limit=1".to_owned()),
        ("get", "/v1/jobs", "/v1/jobs?limit=1000".to_owned()),
        (
            "post",
            "/v1/jobs/{id}/cancel",
            format!("/v1/jobs/{other}/cancel"),
        ),
        (
            "post",
            "/v1/jobs/{id}/cancel",
            format!("/v1/jobs/{other}/cancel"),
        ),
    ] {
        conforms(&doc, method, template, call(&app, method, &path).await).await;
    }
    app.worker.process_next_job().await.unwrap();
    for (template, path) in [
        ("/v1/jobs/{id}", format!("/v1/jobs/{id}")),
        ("/v1/jobs/{id}/plan", format!("/v1/jobs/{id}/plan")),
        ("/v1/jobs/{id}/history", format!("/v1/jobs/{id}/history")),
        (
            "/v1/jobs/{id}/trajectory",
            format!("/v1/jobs/{id}/trajectory"),
        ),
        (
            "/v1/jobs/{id}/trajectory",
            format!("/v1/jobs/{id}/trajectory?format=ros"),
        ),
        (
            "/v1/jobs/{id}/trajectory",
            format!("/v1/jobs/{id}/trajectory?format=csv"),
        ),
        (
            "/v1/jobs/{id}/trajectory",
            format!("/v1/jobs/{id}/trajectory?format=xml"),
        ),
        ("/v1/jobs/{id}/events", format!("/v1/jobs/{id}/events")),
        (
            "/v1/jobs/{id}/plots/{name}",
            format!("/v1/jobs/{id}/plots/top-view.svg"),
        ),
        (
            "/v1/jobs/{id}/plots/{name}",
            format!("/v1/jobs/{id}/plots/nope.svg"),
        ),
        ("/v1/jobs/{id}/vda5050", format!("/v1/jobs/{id}/vda5050")),
        (
            "/v1/jobs/{id}/vda5050",
            format!("/v1/jobs/{id}/vda5050?mapId=%20"),
        ),
        (
            "/v1/jobs/{id}/vda5050",
            format!("/v1/jobs/{id}/vda5050?map=x"),
        ),
        ("/", "/".to_owned()),
        ("/v1/metrics/energy", "/v1/metrics/energy".to_owned()),
        ("/v1/metrics/energy", "/v1/metrics/energy?to=x".to_owned()),
        ("/livez", "/livez".to_owned()),
        ("/readyz", "/readyz".to_owned()),
        ("/metrics", "/metrics".to_owned()),
    ] {
        conforms(&doc, "get", template, call(&app, "get", &path).await).await;
    }
    let url = app.url(&format!("/v1/jobs/{id}/trajectory"));
    let etag = app.client.get(&url).send().await.unwrap().headers()["etag"].clone();
    let cached = app
        .client
        .get(&url)
        .header("if-none-match", etag)
        .send()
        .await
        .unwrap();
    conforms(&doc, "get", "/v1/jobs/{id}/trajectory", cached).await;
    let html = app
        .client
        .get(&url)
        .header("accept", "text/html")
        .send()
        .await
        .unwrap();
    conforms(&doc, "get", "/v1/jobs/{id}/trajectory", html).await;
}

#[test]
fn the_schema_check_rejects_bodies_that_break_the_document() {
    let doc = document();
    let job = json!({ "$ref": "#/components/schemas/Job" });
    assert!(validate(&json!({ "id": "x" }), &job, &doc, "$").is_err());
    let problem = json!({ "$ref": "#/components/schemas/Problem" });
    let ok = json!({ "type": "about:blank", "title": "Not Found", "status": 404, "detail": "d", "instance": "/x" });
    assert!(validate(&ok, &problem, &doc, "$").is_ok());
    let extra = json!({ "type": "about:blank", "title": "T", "status": 404, "detail": "d", "instance": "/x", "stack": "..." });
    assert!(validate(&extra, &problem, &doc, "$").is_err());
    let sample = json!({ "$ref": "#/components/schemas/TrajectorySample" });
    assert!(validate(&json!({ "q_rad": [1, 2] }), &sample, &doc, "$").is_err());
}

#[test]
fn every_api_operation_documents_the_bearer_scheme_and_its_refusals() {
    let doc = document();
    assert_eq!(
        doc["components"]["securitySchemes"]["bearerAuth"]["scheme"],
        "bearer"
    );
    assert_eq!(doc["security"][0]["bearerAuth"], json!([]));
    for (method, path) in mmplan::http::route_table() {
        let op = &doc["paths"][&path][method.to_lowercase()];
        let public = mmplan::http::auth::PUBLIC_PATHS.contains(&path.as_str());
        if public {
            assert_eq!(op["security"], json!([]), "{method} {path} is public");
            continue;
        }
        for status in ["401", "429"] {
            assert!(
                op["responses"][status].is_object(),
                "{method} {path} {status}"
            );
        }
        assert!(op["responses"]["401"]["headers"]["WWW-Authenticate"].is_object());
        assert!(op["responses"]["429"]["headers"]["Retry-After"].is_object());
        if method == "POST" || path == "/v1/metrics/energy" {
            assert!(op["responses"]["403"].is_object(), "{method} {path} 403");
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refusals_of_access_control_validate_against_the_document() {
    use common::auth::{ALICE, ALL_TOKENS, READER, spawn_app_with_tokens};
    let doc = document();
    let app = spawn_app_with_tokens(&ALL_TOKENS, |c| {
        c.concurrent_jobs = Some(0);
        c.rate_limit_per_minute = 1;
        c.rate_limit_burst = 3;
    })
    .await;
    let id = app.submit_ok_as(&ALICE, &job(&[[1.0, 2.0]])).await;
    let anonymous = call(&app, "get", "/v1/jobs").await;
    conforms(&doc, "get", "/v1/jobs", anonymous).await;
    let forbidden = app.submit_as(&READER, &job(&[[1.0, 2.0]])).await;
    conforms(&doc, "post", "/v1/jobs", forbidden).await;
    let forbidden = app.get_as(&ALICE, "/v1/metrics/energy").await;
    conforms(&doc, "get", "/v1/metrics/energy", forbidden).await;
    let own = app.get_as(&ALICE, &format!("/v1/jobs/{id}")).await;
    let body = conforms(&doc, "get", "/v1/jobs/{id}", own).await;
    assert_eq!(body["owner"], "alice");
    let limited = app.get_as(&ALICE, &format!("/v1/jobs/{id}")).await;
    assert_eq!(limited.status(), 429);
    conforms(&doc, "get", "/v1/jobs/{id}", limited).await;
}

/// A validator of the component schema `name` of the document: the test suite's JSON Schema
/// checker with `$ref`s resolved inside the document's components.
struct ComponentValidator<'a> {
    doc: &'a Value,
    schema: Value,
}

impl ComponentValidator<'_> {
    fn errors(&self, body: &Value) -> Vec<String> {
        validate(body, &self.schema, self.doc, "$")
            .err()
            .into_iter()
            .collect()
    }

    fn is_valid(&self, body: &Value) -> bool {
        self.errors(body).is_empty()
    }
}

fn component_validator<'a>(doc: &'a Value, name: &str) -> ComponentValidator<'a> {
    assert!(
        doc["components"]["schemas"].get(name).is_some(),
        "no schema {name}"
    );
    ComponentValidator {
        doc,
        schema: json!({ "$ref": format!("#/components/schemas/{name}") }),
    }
}

fn errors_of(validator: &ComponentValidator<'_>, body: &Value) -> Vec<String> {
    validator.errors(body)
}

/// The `/plan` and `/history` bodies of a planned job.
fn bodies(job: mmplan::job::Job) -> (mmplan::render::PlanRecord, Value, Value) {
    let result = mmplan::planning::plan(&job, crate::shared_maps::control()).unwrap();
    let record = mmplan::render::PlanRecord { job, result };
    let plan = serde_json::from_slice(&mmplan::render::plan_json(&record)).unwrap();
    let history = serde_json::from_slice(&mmplan::render::history_json(&record)).unwrap();
    (record, plan, history)
}

/// Thesis case 1, its first `tasks` tasks, with these planner options.
fn case_1(tasks: usize, planner: Value) -> mmplan::job::Job {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/thesis-case1.json");
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["tasks"].as_array_mut().unwrap().truncate(tasks);
    // A curve needs the robot's limits.
    if planner.get("pareto_points").is_some() {
        doc = crate::common::with_realistic_limits(doc);
    }
    doc["planner"] = planner;
    mmplan::job::Job::from_json_str(&doc.to_string(), &mmplan::job::JobLimits::default()).unwrap()
}

/// The bodies of `GET /v1/jobs/{id}/plan` and `/history` of real plans are valid against the
/// document's `Plan` and `History`: the benchmark plan of thesis case 1, an optimized plan of
/// its first task with a small budget (so that its optimization report, histories and
/// energy–cycle-time curve are filled in) and the optimized plan's record with every
/// optional and nullable field at its other form (absent, `null`, an infeasible plan with
/// violations). Bodies with a field of the wrong type, a required field missing or a field
/// the types do not have are not.
#[test]
fn motion_bodies_of_real_plans_match_their_schema() {
    use mmplan::trajectory::{MotionSegment, PROFILE_INTERVALS, SpeedProfile, TimeLaw};
    let doc = document();
    let motion_schema = component_validator(&doc, "Motion");
    let (mut record, _, _) = bodies(case_1(2, json!({ "kind": "benchmark", "seed": 0 })));
    // A segment on a speed profile too, as time-optimal and retimed plans have them.
    let first = &record.result.plan.motion[0];
    let mut segment = first.segment(0).unwrap();
    let x = [1.0 / segment.time_law.duration_s().powi(2); PROFILE_INTERVALS + 1];
    segment.time_law = TimeLaw::profile(SpeedProfile::new(x).unwrap());
    record.result.plan.motion[0] = MotionSegment::of(&segment, first.start_s);
    let motion: Value =
        serde_json::from_slice(&mmplan::render::motion_json(&record).unwrap()).unwrap();
    let errors = errors_of(&motion_schema, &motion);
    assert!(errors.is_empty(), "{errors:#?}\n{motion}");
    // Every path and time law form was checked.
    let mut types = std::collections::BTreeSet::new();
    for segment in motion["segments"].as_array().unwrap() {
        types.insert(segment["path"]["type"].as_str().unwrap().to_owned());
        types.insert(segment["time_law"]["type"].as_str().unwrap().to_owned());
    }
    let all = ["arm", "line", "platform", "profile", "quadratic"];
    assert_eq!(
        types,
        all.map(String::from).into_iter().collect(),
        "{types:?}"
    );
}

#[test]
fn plan_and_history_bodies_of_real_plans_match_their_schemas() {
    let doc = document();
    let plan_schema = component_validator(&doc, "Plan");
    let history_schema = component_validator(&doc, "History");
    let valid = |plan: &Value, history: &Value, what: &str| {
        let errors = errors_of(&plan_schema, plan);
        assert!(errors.is_empty(), "{what} plan: {errors:#?}\n{plan}");
        let errors = errors_of(&history_schema, history);
        assert!(errors.is_empty(), "{what} history: {errors:#?}\n{history}");
    };

    let (_, benchmark, benchmark_history) =
        bodies(case_1(3, json!({ "kind": "benchmark", "seed": 0 })));
    assert!(benchmark.get("optimization").is_none() && benchmark.get("pareto").is_none());
    assert_eq!(benchmark_history, json!({ "stage1": [], "segments": [] }));
    valid(&benchmark, &benchmark_history, "benchmark");

    let (mut record, optimized, history) = bodies(case_1(
        1,
        json!({
            "kind": "optimized", "seed": 3, "max_iterations": 5, "pareto_points": 3,
        }),
    ));
    assert!(
        optimized["optimization"]["segments"]
            .as_array()
            .unwrap()
            .len()
            > 1
    );
    assert!(
        optimized["optimization"]["saving"].is_number(),
        "{optimized}"
    );
    assert!(optimized["pareto"]["points"].as_array().unwrap().len() >= 2);
    for termination in std::iter::once(&optimized["optimization"]["stage1"]["termination"]).chain(
        optimized["optimization"]["segments"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| &s["termination"]),
    ) {
        assert!(termination["kind"].is_string(), "{termination}");
    }
    assert!(!history["stage1"].as_array().unwrap().is_empty());
    assert!(
        !history["segments"][0]["entries"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    valid(&optimized, &history, "optimized");

    // The other forms: an infeasible plan with its violations (the service stores none, the
    // types allow it), no clearance certificate (plans stored before it existed), no feasible
    // benchmark, a segment run without a feasible solution, a curve without a benchmark.
    let plan = &mut record.result.plan;
    plan.feasible = false;
    plan.feasibility.feasible = false;
    plan.feasibility.min_clearance_m = None;
    plan.feasibility.violations = [
        mmplan::planning::Check::JointTorque,
        mmplan::planning::Check::Clearance,
    ]
    .into_iter()
    .map(|check| mmplan::planning::Violation {
        check,
        amount: 0.25,
        unit: check.unit().into(),
        task: 0,
        segment: 1,
        kind: plan.segments[1].kind,
        sample: 7,
        t_s: 1.5,
        detail: String::new(),
        samples_violating: 3,
    })
    .collect();
    plan.segments[0].min_clearance_m = None;
    let report = plan.optimization.as_mut().unwrap();
    report.benchmark_energy_j = None;
    report.saving = None;
    report.benchmark_unavailable = Some("tasks[0]: no feasible benchmark stop".into());
    report.segments[0].initial_energy_j = None;
    let pareto = plan.pareto.as_mut().unwrap();
    pareto.benchmark_duration_s = None;
    pareto.benchmark_energy_j = None;
    let other: Value = serde_json::from_slice(&mmplan::render::plan_json(&record)).unwrap();
    assert_eq!(other["optimization"]["saving"], Value::Null);
    assert!(other["summary"]["infeasibility"].is_string(), "{other}");
    valid(&other, &history, "other forms");

    // Each of these breaks the body's type (`None`: the field removed): the schemas refuse it.
    let refused =
        |validator: &ComponentValidator<'_>, body: &Value, pointer: &str, to: Option<Value>| {
            let mut body = body.clone();
            let (parent, key) = pointer.rsplit_once('/').unwrap();
            let parent = body
                .pointer_mut(parent)
                .unwrap_or_else(|| panic!("{pointer}"));
            let parent = parent.as_object_mut().unwrap();
            match to {
                Some(v) => {
                    parent.insert(key.to_owned(), v);
                }
                None => assert!(parent.remove(key).is_some(), "{pointer}"),
            }
            assert!(
                !validator.is_valid(&body),
                "the schema accepts the body with {pointer} changed"
            );
        };
    for (pointer, to) in [
        ("/summary", None),
        ("/seed", Some(json!("3"))),
        ("/samples", Some(json!([]))),
        ("/energy/arm_j", Some(Value::Null)),
        ("/stops/0/platform", Some(json!([0.0, 1.0]))),
        ("/stops/0/q_start", Some(json!(vec![0.0; 7]))),
        ("/stops/0/branch", Some(json!([1, -1]))),
        ("/segments/0/samples", Some(json!([0, 1, 2]))),
        ("/segments/0/kind", Some(json!("PlatformMove"))),
        ("/feasibility/required_clearance_m", None),
        ("/feasibility/min_clearance_m", Some(Value::Null)),
        ("/optimization/saving", None),
        ("/optimization/stage1/termination", Some(json!("Done"))),
        (
            "/optimization/stage1/termination",
            Some(json!({ "IterationCap": {} })),
        ),
        (
            "/optimization/segments/0/termination/kind",
            Some(json!("Converged")),
        ),
        ("/optimization/segments/0/initial_energy_j", None),
        ("/pareto/benchmark_energy_j", Some(Value::Null)),
        ("/summary/energy_j/total", None),
        ("/summary/saving", Some(Value::Null)),
        ("/summary/segments/0/kind", Some(json!(3))),
    ] {
        refused(&plan_schema, &optimized, pointer, to);
    }
    refused(
        &plan_schema,
        &other,
        "/feasibility/violations/0/check",
        Some(json!("JointTorque")),
    );
    for (pointer, to) in [
        ("/stage1", None),
        ("/stage1/0/best_cost", Some(Value::Null)),
        ("/stage1/0/penalized", Some(json!(0))),
        ("/segments/0/entries", Some(json!({}))),
        ("/segments/0/extra", Some(json!(1))),
    ] {
        refused(&history_schema, &history, pointer, to);
    }
}

/// Every property of the plan's and the history's schemas is described (from the doc
/// comments of their types), or is a reference to a described schema.
#[test]
fn every_field_of_the_plan_and_the_history_is_described() {
    let doc = document();
    let schemas = doc["components"]["schemas"].as_object().unwrap();
    let mut pending = vec!["Plan".to_owned(), "History".to_owned()];
    let mut seen = std::collections::BTreeSet::new();
    while let Some(name) = pending.pop() {
        if !seen.insert(name.clone()) {
            continue;
        }
        let schema = &schemas[&name];
        assert!(
            schema.get("description").is_some(),
            "{name} is not described"
        );
        let text = schema.to_string();
        for part in text.split("#/components/schemas/").skip(1) {
            pending.push(part.split('"').next().unwrap().to_owned());
        }
        if let Some(props) = schema["properties"].as_object() {
            for (field, p) in props {
                assert!(
                    p.get("description").is_some() || p.get("$ref").is_some(),
                    "{name}.{field} is not described"
                );
            }
        }
    }
    assert!(seen.len() > 15, "{seen:?}");
}
