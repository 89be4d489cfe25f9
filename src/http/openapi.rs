//! The OpenAPI 3.1 document of the API (`openapi/openapi.json`). Each operation is declared
//! once, on its handler (`#[utoipa::path]`: summary and description from its doc comment, its
//! parameters, request body and answers), and the router is built from the same declarations
//! (`super::api`), so the document lists exactly the routes served. The schemas of the request
//! and response bodies are derived from the types that (de)serialize them (utoipa): the job
//! document and the robot description with their ranges and defaults, the job resource, the
//! trajectory table and its ROS layout, the VDA 5050 order, the energy metrics and problem
//! details, the plan (without its samples, with its summary), its continuous motion and the
//! convergence histories. Here are the answers and parameters the operations share, and what
//! the access control adds to each operation (401, 403 and 429, or none for a public one, as
//! `super::auth::access_for` decides). `tests/openapi.rs` fails when the checked-in file
//! differs from [`document`].

use super::auth::{Access, access_for};
use super::describe::{problem, retry_after, string_header};
use super::error::Problem;
use super::jobs::resource::{JobLinks, JobList, JobResource};
use super::ops::{EnergyReport, EnergyWindowEcho, Health};
use crate::dynamics::Energy;
use crate::fleet::vda5050::{
    Action, ActionParameter, BlockingType, Edge, Node, NodePosition, Order, OrientationType,
    ParameterValue,
};
use crate::fleet::{ControlPoint, Nurbs};
use crate::job::{
    EndDoc, InitialSolution, JobDocument, Objective, ObstacleDoc, OnTimeBudget, PlannerKind,
    PlannerOptionsDoc, Stage1Cost, StartDoc, TaskDoc, TaskOrder, WorkspaceDoc,
};
use crate::optimize::{ClockKind, HistoryEntry, TerminationReason};
use crate::planning::optimized::{
    ConvergenceHistory, OptimizationReport, SegmentHistory, SegmentOptimization, StageReport,
    Truncation, TruncationReason,
};
use crate::planning::{
    Check, EnergyTotals, FailureKind, FeasibilityReport, JobFailure, ParetoCurve, ParetoPoint,
    PlanSummary, Progress, SegmentEnergy, Stage, Stop, Violation,
};
use crate::render::trajectory_format::{
    Header, JointTrajectory, JointTrajectoryPoint, RosDuration, RosTrajectory,
};
use crate::render::{MotionBody, PlanBody, TrajectorySample, TrajectoryTable};
use crate::robot::{
    DhRowSpec, JointLimitSpec, LinkSpec, MotionLimitsSpec, PlatformSpec, RobotSpec,
};
use crate::store::{EnergyAggregate, JobState};
use crate::trajectory::{
    MotionPath, MotionSegment, QuarticCoefficients, SegmentKind, SegmentSummary, TimeLawForm,
};
use crate::validation::FieldError;
use axum::http::Method;
use serde_json::{Map, Value, json};
use utoipa::OpenApi;
use utoipa::openapi::response::ResponseBuilder;

/// The component schemas: every body's schema and the schemas they refer to.
#[derive(OpenApi)]
#[openapi(components(schemas(
    JobDocument,
    WorkspaceDoc,
    ObstacleDoc,
    StartDoc,
    EndDoc,
    TaskDoc,
    PlannerOptionsDoc,
    PlannerKind,
    InitialSolution,
    Stage1Cost,
    Objective,
    OnTimeBudget,
    TaskOrder,
    RobotSpec,
    MotionLimitsSpec,
    PlanBody,
    MotionBody,
    MotionSegment,
    MotionPath,
    QuarticCoefficients,
    TimeLawForm,
    Stop,
    Energy,
    SegmentSummary,
    SegmentKind,
    FeasibilityReport,
    Violation,
    Check,
    OptimizationReport,
    StageReport,
    SegmentOptimization,
    TerminationReason,
    Truncation,
    TruncationReason,
    ClockKind,
    PlanSummary,
    EnergyTotals,
    SegmentEnergy,
    ConvergenceHistory,
    SegmentHistory,
    HistoryEntry,
    ParetoCurve,
    ParetoPoint,
    PlatformSpec,
    DhRowSpec,
    LinkSpec,
    JointLimitSpec,
    JobResource,
    JobLinks,
    JobList,
    JobState,
    Progress,
    Stage,
    JobFailure,
    FailureKind,
    TrajectoryTable,
    TrajectorySample,
    RosTrajectory,
    JointTrajectory,
    JointTrajectoryPoint,
    Header,
    RosDuration,
    Order,
    Node,
    NodePosition,
    Edge,
    Action,
    ActionParameter,
    ParameterValue,
    BlockingType,
    OrientationType,
    Nurbs,
    ControlPoint,
    EnergyReport,
    EnergyAggregate,
    EnergyWindowEcho,
    Problem,
    FieldError,
    Health,
)))]
pub struct Components;

fn reference(name: &str) -> Value {
    json!({ "$ref": format!("#/components/schemas/{name}") })
}

/// The component schema of one event of `GET /v1/jobs/{id}/events`.
pub const JOB_EVENT: &str = "JobEvent";

/// The component schemas of the events of `GET /v1/jobs/{id}/events`, one per event type with
/// the schema of its data, and [`JOB_EVENT`], any one of them. OpenAPI 3.1 has no schema for
/// the items of a stream: the media type's schema is the stream as a string, its description
/// and `x-item-schema` name [`JOB_EVENT`].
fn event_schemas() -> Map<String, Value> {
    let event = |name: &str, description: &str, data: Value| {
        json!({
            "type": "object",
            "description": description,
            "required": ["event", "data"],
            "properties": {
                "event": { "type": "string", "const": name, "description": "The event type" },
                "id": { "type": "string", "description": "Sequence number of the event in this stream" },
                "data": data,
                "retry": { "type": "integer", "minimum": 0,
                           "description": "Reconnection time [ms]" },
            },
        })
    };
    let job = json!({ "type": "string", "contentMediaType": "application/json",
                      "contentSchema": reference("Job"),
                      "description": "The job resource (a Job) as JSON" });
    let text = |description: &str| json!({ "type": "string", "description": description });
    let events = [
        (
            "JobStatusEvent",
            event(
                "status",
                "The job resource after a change of state or progress",
                job.clone(),
            ),
        ),
        (
            "JobEndEvent",
            event(
                "end",
                "The job resource once the job has ended; the stream closes",
                job,
            ),
        ),
        (
            "JobShutdownEvent",
            event(
                "shutdown",
                "The server is stopping; reconnect to another instance",
                text("Why the stream closes"),
            ),
        ),
        (
            "JobErrorEvent",
            event(
                "error",
                "The job could not be read; the stream closes",
                text("What went wrong"),
            ),
        ),
    ];
    let mut out = Map::new();
    out.insert(JOB_EVENT.into(), json!({
        "description": "One Server-Sent Event of GET /v1/jobs/{id}/events: its fields (event, id, data, retry) as an object, by event type",
        "oneOf": events.iter().map(|(name, _)| reference(name)).collect::<Vec<_>>(),
    }));
    for (name, schema) in events {
        out.insert(name.into(), schema);
    }
    out
}

const AUTH_TEXT: &str = "Access control: bearer tokens (`Authorization: Bearer <token>`), each \
with a role: `submit` (submit and cancel jobs, read its own jobs and their results; other \
clients' jobs answer 404), `read` (read every job and the energy metrics), `admin` \
(everything). It is off by default on a loopback address without configured tokens and on \
whenever the service binds another address. `/livez`, `/readyz` and `/metrics` are public. \
Each caller is rate limited (429 with Retry-After).";

/// Close every object schema reachable from the component schemas `roots`
/// (`additionalProperties: false`). Their bodies carry exactly the fields of their types, but
/// the types accept unknown fields when they are read back (plans stored by other versions),
/// so their derived schemas are open.
fn close_objects(schemas: &mut Map<String, Value>, roots: &[&str]) {
    fn refs(v: &Value, out: &mut Vec<String>) {
        match v {
            Value::Object(map) => {
                if let Some(Value::String(r)) = map.get("$ref")
                    && let Some(name) = r.strip_prefix("#/components/schemas/")
                {
                    out.push(name.to_owned());
                }
                map.values().for_each(|sub| refs(sub, out));
            }
            Value::Array(items) => items.iter().for_each(|sub| refs(sub, out)),
            _ => {}
        }
    }
    fn close(v: &mut Value) {
        match v {
            Value::Object(map) => {
                assert!(
                    !map.contains_key("allOf"),
                    "the parts of an allOf cannot each be closed"
                );
                if map.contains_key("properties") && !map.contains_key("additionalProperties") {
                    map.insert("additionalProperties".into(), Value::Bool(false));
                }
                map.values_mut().for_each(close);
            }
            Value::Array(items) => items.iter_mut().for_each(close),
            _ => {}
        }
    }
    let mut pending: Vec<String> = roots.iter().map(|r| (*r).to_owned()).collect();
    let mut seen = std::collections::BTreeSet::new();
    while let Some(name) = pending.pop() {
        if !seen.insert(name.clone()) {
            continue;
        }
        let schema = schemas
            .get_mut(&name)
            .unwrap_or_else(|| panic!("schema {name}"));
        close(schema);
        refs(schema, &mut pending);
    }
}

/// The whole document, from the router's operations `api`.
pub fn document(api: utoipa::openapi::OpenApi) -> Value {
    let mut doc = serde_json::to_value(api).expect("the document is JSON");
    let schemas = doc["components"]["schemas"]
        .as_object_mut()
        .expect("components.schemas");
    close_objects(schemas, &["Plan", "History"]);
    schemas.extend(event_schemas());
    // A number with a zero fraction is also an integer in JSON Schema: the value of an action
    // parameter matches any of its forms, not exactly one.
    let value = schemas
        .get_mut("ParameterValue")
        .and_then(Value::as_object_mut)
        .expect("ParameterValue");
    if let Some(forms) = value.remove("oneOf") {
        value.insert("anyOf".into(), forms);
    }
    let json = |response: ResponseBuilder| {
        serde_json::to_value(response.build()).expect("a response is JSON")
    };
    for (path, ops) in doc["paths"].as_object_mut().expect("paths").iter_mut() {
        for (method, op) in ops.as_object_mut().expect("operations").iter_mut() {
            let method = Method::from_bytes(method.to_uppercase().as_bytes()).expect("a method");
            let access = access_for(&method, Some(path));
            if access == Access::Public {
                op["security"] = json!([]);
                op["description"] =
                    json!("Public: no token and no rate limit, also while access control is on.");
                continue;
            }
            let responses = op["responses"].as_object_mut().expect("responses");
            let unauthorized =
                problem("Missing or invalid bearer token (only while access control is on)")
                    .header(
                        "WWW-Authenticate",
                        string_header(
                            "Bearer realm=\"mmplan\" (with error=\"invalid_token\" for a wrong \
                             token)",
                        ),
                    );
            responses.insert("401".into(), json(unauthorized));
            if matches!(access, Access::Write | Access::Fleet) {
                responses.insert(
                    "403".into(),
                    json(problem("The token's role does not allow this request")),
                );
            }
            let limited = problem(
                "The caller's rate limit is exhausted (per token; per client IP without one)",
            )
            .header(
                "Retry-After",
                retry_after("Seconds until a request is allowed again"),
            );
            responses.insert("429".into(), json(limited));
        }
    }
    doc["info"] = json!({
        "title": "mmplan planning service",
        "version": "1.0.0",
        "description": format!("Energy-optimal planning jobs for a mobile manipulator. Every error is application/problem+json (RFC 9457). {AUTH_TEXT}"),
    });
    doc["jsonSchemaDialect"] = json!("https://json-schema.org/draft/2020-12/schema");
    doc["security"] = json!([{ "bearerAuth": [] }]);
    doc["components"]["securitySchemes"] = json!({ "bearerAuth": {
        "type": "http", "scheme": "bearer",
        "description": "An opaque token; the service keeps only its SHA-256 (`mmplan token hash`).",
    }});
    doc
}

/// The operations of the router's `api`: (method in capitals, path template).
pub fn operations(api: utoipa::openapi::OpenApi) -> Vec<(String, String)> {
    let paths = serde_json::to_value(api.paths).expect("the paths are JSON");
    let mut out = Vec::new();
    for (path, item) in paths.as_object().expect("paths") {
        for (method, op) in item.as_object().expect("a path item") {
            if op.get("responses").is_some() {
                out.push((method.to_uppercase(), path.clone()));
            }
        }
    }
    out
}

/// The document as written to `openapi/openapi.json`: pretty JSON with a final newline.
pub fn document_text(api: utoipa::openapi::OpenApi) -> String {
    let mut text = serde_json::to_string_pretty(&document(api)).expect("the document is JSON");
    text.push('\n');
    text
}
