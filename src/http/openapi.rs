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
use super::error::Problem;
use super::ops::{EnergyReport, EnergyWindowEcho, Health};
use super::resource::{JobLinks, JobList, JobResource};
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
    Check, EnergyTotals, FeasibilityReport, ParetoCurve, ParetoPoint, PlanSummary, SegmentEnergy,
    Stop, Violation,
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
use std::collections::BTreeMap;
use utoipa::openapi::content::Content;
use utoipa::openapi::header::{Header as ResponseHeader, HeaderBuilder};
use utoipa::openapi::path::{Parameter, ParameterBuilder, ParameterIn};
use utoipa::openapi::response::{Response, ResponseBuilder};
use utoipa::openapi::schema::{Object, ObjectBuilder, Schema, SchemaFormat, SchemaType, Type};
use utoipa::openapi::{Ref, RefOr, Required};
use utoipa::{IntoParams, IntoResponses, OpenApi, PartialSchema, ToSchema};

/// Schemas of values the planning core reports, whose types carry no schema of their own:
/// the progress of a running job and the failure object of a failed one.
pub mod schemas {
    use utoipa::ToSchema;

    /// Where a running job is.
    #[derive(ToSchema)]
    #[allow(dead_code)]
    pub struct Progress {
        stage: Stage,
        /// Segment k (1-based) of `segments`; stage 2 only.
        #[schema(minimum = 1)]
        segment: Option<u32>,
        /// Segments of stage 2.
        #[schema(minimum = 1)]
        segments: Option<u32>,
        /// Optimizer iteration of the current run.
        iteration: u64,
        /// Best cost so far (stage 1: path cost [m]; stage 2: energy [J]); `null` while the
        /// best is penalized.
        best_cost: Option<f64>,
        /// Cost-function evaluations of the current run.
        evaluations: u64,
    }

    /// The step a job is in: `planning` (started; the benchmark planner reports nothing
    /// else), `stop_optimization` (stage 1 of the optimizer: platform stops and paths) or
    /// `segment_optimization` (stage 2: per-segment paths and time laws).
    #[derive(ToSchema)]
    #[serde(rename_all = "snake_case")]
    #[allow(dead_code)]
    pub enum Stage {
        Planning,
        StopOptimization,
        SegmentOptimization,
    }

    /// Why a job failed.
    #[derive(ToSchema)]
    #[allow(dead_code)]
    pub struct JobFailure {
        /// What kind of failure: no platform stop serves a task; another reason a task or a
        /// segment cannot be planned; a plan that fails the feasibility pass; the time
        /// budget; attempts that did not finish; an error inside the service; a takt time
        /// (`planner.cycle_time_s`) shorter than the fastest plan, whose cycle time [s] is
        /// `amount`; no collision-free route to the job's `end` pose.
        #[serde(rename = "type")]
        kind: FailureKind,
        /// The whole explanation in one line.
        detail: String,
        /// 0-based `tasks[i]` of the job document.
        #[serde(default)]
        #[schema(minimum = 0)]
        task: Option<u32>,
        /// The blocking check: reach, joint_limits, singularity, clearance, path,
        /// energy_estimate for stops; a feasibility check (joint_limits, singularity,
        /// tipping, platform_collision, arm_collision, clearance, task_line, platform_speed,
        /// platform_acceleration, platform_yaw_rate, platform_yaw_acceleration,
        /// joint_velocity, joint_torque) for plans; cycle_time for a takt that is too short.
        #[serde(default)]
        check: Option<String>,
        /// How far the check is missed, in `unit`.
        #[serde(default)]
        amount: Option<f64>,
        /// m, rad, N, m/s, m/s², rad/s, rad/s², N·m, s, or empty for σ_min.
        #[serde(default)]
        unit: Option<String>,
    }

    /// The kinds of failure (`type` of a failed job's `failure`).
    #[derive(ToSchema)]
    #[serde(rename_all = "kebab-case")]
    #[allow(dead_code)]
    pub enum FailureKind {
        NoFeasibleStop,
        TaskUnplannable,
        SegmentUnplannable,
        InfeasiblePlan,
        TimeBudgetExceeded,
        Abandoned,
        InternalError,
        CycleTimeTooShort,
        EndUnreachable,
    }
}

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
    schemas::Progress,
    schemas::JobFailure,
    schemas::FailureKind,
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

/// Problem types this API answers with besides `about:blank`.
pub const STORAGE_UNAVAILABLE: &str = "urn:mmplan:problem:storage-unavailable";

fn problem(description: &str) -> ResponseBuilder {
    ResponseBuilder::new().description(description).content(
        super::PROBLEM_JSON,
        Content::new(Some(Ref::from_schema_name("Problem"))),
    )
}

fn integer_at_least_1() -> Object {
    ObjectBuilder::new()
        .schema_type(Type::Integer)
        .minimum(Some(1))
        .build()
}

fn retry_after(description: &str) -> ResponseHeader {
    HeaderBuilder::new()
        .schema(Some(integer_at_least_1()))
        .description(Some(description))
        .build()
}

fn string_header(description: &str) -> ResponseHeader {
    HeaderBuilder::new()
        .schema(Some(Object::with_type(Type::String)))
        .description(Some(description))
        .build()
}

/// `ETag` of a download.
fn etag() -> ResponseHeader {
    string_header("Strong ETag of the representation")
}

/// The answers an operation may give besides its own, one type per status as the
/// `responses(...)` of the operations name them (every error is problem+json), and
/// [`answers::Download`], what every download answers besides its 200.
pub mod answers {
    use super::*;

    macro_rules! answer {
        ($(#[$doc:meta])* $name:ident: $status:literal => $response:expr) => {
            $(#[$doc])*
            pub struct $name;

            impl IntoResponses for $name {
                fn responses() -> BTreeMap<String, RefOr<Response>> {
                    BTreeMap::from([($status.to_owned(), RefOr::T($response.build()))])
                }
            }
        };
    }

    answer!(
        /// 304 of a conditional download.
        NotModified: "304" => ResponseBuilder::new()
            .description("Not modified (If-None-Match matched)")
            .header("ETag", etag())
    );
    answer!(BadRequest: "400" => problem(
        "Malformed request: a body that is not JSON (type malformed-body, with line and \
         column), an unknown or unparsable parameter",
    ));
    answer!(NotFound: "404" => problem(
        "No such job (or one the caller may not see), or no such resource"
    ));
    answer!(NotAcceptable: "406" => problem("None of the accepted media types can be produced"));
    answer!(Conflict: "409" => problem(
        "The job is not in a state that has this resource or allows this"
    ));
    answer!(PayloadTooLarge: "413" => problem("Request body larger than the configured limit"));
    answer!(UnsupportedMediaType: "415" => problem("The body is not application/json"));
    answer!(Unprocessable: "422" => problem(
        "JSON that breaks a rule: errors[] names each field path and the rule it breaks",
    ));
    answer!(Internal: "500" => problem(
        "An error inside the service (logged with the reference in detail)"
    ));
    answer!(
        /// 503 of an operation the request timeout applies to.
        Unavailable: "503" => problem(
            "Unavailable: the storage cannot be read or written (type storage-unavailable), \
             the service is shutting down (shutting-down), the queue is full (queue-full), or \
             the answer did not start within the request timeout (request-timeout)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );
    answer!(
        /// 503 of the event stream, which no request timeout cuts.
        StreamUnavailable: "503" => problem(
            "Unavailable: the storage cannot be read or written (type storage-unavailable) or \
             the service is shutting down (shutting-down)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );
    answer!(
        /// 503 of `/readyz`.
        NotReady: "503" => problem(
            "Not ready: draining (shutting-down) or the database does not answer within 1 s \
             (storage-unavailable)",
        )
        .header("Retry-After", retry_after("Seconds after which a retry may succeed"))
    );

    /// What every download answers besides its 200: 304 for a matching `If-None-Match`, 400,
    /// 404, 409 for a job that has not succeeded, 500 and 503.
    pub struct Download;

    impl IntoResponses for Download {
        fn responses() -> BTreeMap<String, RefOr<Response>> {
            let mut all = NotModified::responses();
            all.extend(BadRequest::responses());
            all.extend(NotFound::responses());
            all.extend(Conflict::responses());
            all.extend(Internal::responses());
            all.extend(Unavailable::responses());
            all
        }
    }
}

/// A schema of the values `values` (strings) without a type of its own.
pub fn one_of_names(values: &[&str]) -> RefOr<Schema> {
    ObjectBuilder::new()
        .schema_type(SchemaType::AnyValue)
        .enum_values(Some(values.iter().copied()))
        .build()
        .into()
}

/// The parameters operations share: the job id of the path, and the request headers of
/// submissions and of conditional and compressed downloads.
pub mod params {
    use super::*;

    fn header(name: &str, schema: Object, description: Option<&str>) -> Parameter {
        ParameterBuilder::new()
            .name(name)
            .parameter_in(ParameterIn::Header)
            .required(Required::False)
            .schema(Some(schema))
            .description(description)
            .build()
    }

    /// `Idempotency-Key` of a submission.
    pub struct IdempotencyKey;

    impl IntoParams for IdempotencyKey {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            let key = ObjectBuilder::new()
                .schema_type(Type::String)
                .min_length(Some(1))
                .max_length(Some(255))
                .build();
            vec![header(
                "Idempotency-Key",
                key,
                Some("Same key and body return the same job; same key with another body is 422"),
            )]
        }
    }

    /// `{id}`: the job id.
    pub struct JobId;

    impl IntoParams for JobId {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            vec![
                ParameterBuilder::new()
                    .name("id")
                    .parameter_in(ParameterIn::Path)
                    .required(Required::True)
                    .schema(Some(
                        ObjectBuilder::new()
                            .schema_type(Type::String)
                            .format(Some(SchemaFormat::Custom("uuid".into()))),
                    ))
                    .description(Some("Job id (UUID v7)"))
                    .build(),
            ]
        }
    }

    /// `If-None-Match`, then `Accept-Encoding`, of a conditional download.
    pub struct Conditional;

    impl IntoParams for Conditional {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            let mut all = vec![header(
                "If-None-Match",
                Object::with_type(Type::String),
                None,
            )];
            all.extend(AcceptEncoding::into_params(|| None));
            all
        }
    }

    /// `Accept-Encoding` of a compressed download.
    pub struct AcceptEncoding;

    impl IntoParams for AcceptEncoding {
        fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
            vec![header(
                "Accept-Encoding",
                Object::with_type(Type::String),
                Some("gzip is honoured"),
            )]
        }
    }
}

/// Schemas of bodies that are not JSON.
pub mod bodies {
    use super::*;

    macro_rules! text {
        ($(#[$doc:meta])* $name:ident => $schema:expr) => {
            $(#[$doc])*
            pub struct $name;

            impl PartialSchema for $name {
                fn schema() -> RefOr<Schema> {
                    RefOr::T(Schema::Object($schema.build()))
                }
            }

            impl ToSchema for $name {}
        };
    }

    fn text(description: &str) -> ObjectBuilder {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .description(Some(description))
    }

    text!(
        /// The CSV form of the trajectory.
        TrajectoryCsv => text("Header row, SI units in the column names")
    );
    text!(
        /// An SVG plot.
        Svg => text("The SVG document (UTF-8 XML)").content_media_type("image/svg+xml")
    );
    text!(
        /// The event stream of a job.
        EventStream => text(
            "Server-Sent Events; each event is a JobEvent (#/components/schemas/JobEvent): event \
             status or end with the job resource as JSON in data, or shutdown or error with a text",
        )
    );
}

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

/// An accepted example job: thesis case 1 with the benchmark planner, a small iteration and
/// time budget (the example of `POST /v1/jobs`).
pub fn example_job() -> Value {
    json!({
        "workspace": { "x_min_m": -3.0, "x_max_m": 3.0, "y_min_m": -1.0, "y_max_m": 5.0,
                       "wall_height_m": 0.5 },
        "start": { "x_m": -2.25, "y_m": 3.0, "theta_rad": std::f64::consts::FRAC_PI_2 },
        "tasks": [{ "position_m": [-2.0, 5.05, 0.7], "heading_rad": std::f64::consts::FRAC_PI_2 }],
        "planner": { "kind": "optimized", "max_iterations": 5, "time_budget_s": 10.0 },
    })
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

/// The whole document.
pub fn document() -> Value {
    let api = super::api(std::time::Duration::MAX).into_openapi();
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

/// The document's operations: (method in capitals, path template), as the router serves them.
pub fn operations() -> Vec<(String, String)> {
    let api = super::api(std::time::Duration::MAX).into_openapi();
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
pub fn document_text() -> String {
    let mut text = serde_json::to_string_pretty(&document()).expect("the document is JSON");
    text.push('\n');
    text
}
