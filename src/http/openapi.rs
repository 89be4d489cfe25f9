//! The OpenAPI 3.1 document of the API (`openapi/openapi.json`). The schemas of the request
//! and response bodies are derived from the types that (de)serialize them (utoipa): the job
//! document and the robot description with their ranges and defaults, the job resource, the
//! trajectory table and its ROS layout, the VDA 5050 order, the energy metrics and problem
//! details, the plan (without its samples, with its summary), its continuous motion and the
//! convergence histories.
//! The operations, their parameters and answers are listed here, beside the route table they
//! must match. `tests/openapi.rs` fails when the checked-in file differs from [`document`].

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
use serde_json::{Map, Value, json};
use utoipa::OpenApi;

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
struct Components;

/// Problem types this API answers with besides `about:blank`.
pub const STORAGE_UNAVAILABLE: &str = "urn:mmplan:problem:storage-unavailable";

fn reference(name: &str) -> Value {
    json!({ "$ref": format!("#/components/schemas/{name}") })
}

fn problem(description: &str) -> Value {
    json!({
        "description": description,
        "content": { "application/problem+json": { "schema": reference("Problem") } },
    })
}

fn retry_after(description: &str) -> Value {
    json!({ "Retry-After": {
        "schema": { "type": "integer", "minimum": 1 },
        "description": description,
    }})
}

/// The answers an operation may give besides its own: every error status it can produce.
fn errors(codes: &[u16]) -> Map<String, Value> {
    let mut out = Map::new();
    for &code in codes {
        let answer = match code {
            400 => problem(
                "Malformed request: a body that is not JSON (type malformed-body, with line and \
                 column), an unknown or unparsable parameter",
            ),
            404 => problem("No such job (or one the caller may not see), or no such resource"),
            406 => problem("None of the accepted media types can be produced"),
            409 => problem("The job is not in a state that has this resource or allows this"),
            413 => problem("Request body larger than the configured limit"),
            415 => problem("The body is not application/json"),
            422 => problem(
                "JSON that breaks a rule: errors[] names each field path and the rule it breaks",
            ),
            500 => problem("An error inside the service (logged with the reference in detail)"),
            503 => {
                let mut answer = problem(
                    "Unavailable: the storage cannot be read or written (type \
                     storage-unavailable), the service is shutting down (shutting-down), or \
                     the queue is full (queue-full)",
                );
                answer["headers"] = retry_after("Seconds after which a retry may succeed");
                answer
            }
            other => panic!("no description of status {other}"),
        };
        out.insert(code.to_string(), answer);
    }
    out
}

fn json_answer(description: &str, schema: Value) -> Value {
    json!({ "description": description, "content": { "application/json": { "schema": schema } } })
}

fn with(mut responses: Map<String, Value>, status: &str, answer: Value) -> Map<String, Value> {
    responses.insert(status.to_owned(), answer);
    responses
}

fn query(name: &str, description: &str, schema: Value) -> Value {
    json!({ "name": name, "in": "query", "required": false, "schema": schema,
            "description": description })
}

fn id_parameter() -> Value {
    json!({ "name": "id", "in": "path", "required": true,
            "schema": { "type": "string", "format": "uuid" }, "description": "Job id (UUID v7)" })
}

fn etag() -> Value {
    json!({ "ETag": { "schema": { "type": "string" },
                      "description": "Strong ETag of the representation" } })
}

fn conditional() -> Vec<Value> {
    vec![
        json!({ "name": "If-None-Match", "in": "header", "schema": { "type": "string" } }),
        json!({ "name": "Accept-Encoding", "in": "header", "schema": { "type": "string" },
                "description": "gzip is honoured" }),
    ]
}

fn not_modified() -> Value {
    json!({ "description": "Not modified (If-None-Match matched)", "headers": etag() })
}

fn download(description: &str, schema: Value) -> Map<String, Value> {
    let mut ok = json_answer(description, schema);
    ok["headers"] = etag();
    let responses = with(errors(&[400, 404, 409, 500, 503]), "200", ok);
    with(responses, "304", not_modified())
}

/// Text of a VDA 5050 parameter: 1 to 128 characters, not blank, no control characters.
fn vda_text() -> Value {
    json!({ "type": "string", "minLength": 1, "maxLength": 128,
            "pattern": "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\s\\u0000-\\u001f\\u007f-\\u009f][^\\u0000-\\u001f\\u007f-\\u009f]*$" })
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
/// time budget.
fn example_job() -> Value {
    json!({
        "workspace": { "x_min_m": -3.0, "x_max_m": 3.0, "y_min_m": -1.0, "y_max_m": 5.0,
                       "wall_height_m": 0.5 },
        "start": { "x_m": -2.25, "y_m": 3.0, "theta_rad": std::f64::consts::FRAC_PI_2 },
        "tasks": [{ "position_m": [-2.0, 5.05, 0.7], "heading_rad": std::f64::consts::FRAC_PI_2 }],
        "planner": { "kind": "optimized", "max_iterations": 5, "time_budget_s": 10.0 },
    })
}

fn paths() -> Value {
    let state_enum = json!({ "enum": ["queued", "running", "succeeded", "failed", "cancelled"] });
    let time = json!({ "type": "string", "format": "date-time" });
    let mut submit = with(
        errors(&[400, 413, 415, 422, 500, 503]),
        "202",
        json_answer(
            "Queued (or replayed, with Idempotent-Replayed: true)",
            reference("Job"),
        ),
    );
    submit["202"]["headers"] = json!({ "Location": { "schema": { "type": "string" } } });
    let mut list = with(
        errors(&[400, 500, 503]),
        "200",
        json_answer(
            "One page; `Link: <...>; rel=\"next\"` when there is another",
            reference("JobList"),
        ),
    );
    list["200"]["headers"] = json!({ "Link": { "schema": { "type": "string" } } });
    let mut trajectory = with(
        errors(&[400, 404, 406, 409, 422, 500, 503]),
        "200",
        json!({ "description": "The trajectory", "headers": etag(), "content": {
            "application/json": { "schema": reference("TrajectoryTable") },
            "text/csv": { "schema": { "type": "string",
                                      "description": "Header row, SI units in the column names" } },
            "application/vnd.ros.joint-trajectory+json": { "schema": reference("RosTrajectory") },
        }}),
    );
    trajectory.insert("304".into(), not_modified());
    let mut plot = with(
        errors(&[400, 404, 409, 500, 503]),
        "200",
        json!({ "description": "The plot", "headers": etag(),
                "content": { "image/svg+xml": { "schema": {
                    "type": "string", "contentMediaType": "image/svg+xml",
                    "description": "The SVG document (UTF-8 XML)" } } } }),
    );
    plot.insert("304".into(), not_modified());
    let mut ready = with(
        errors(&[503]),
        "200",
        json_answer("Ready", reference("Health")),
    );
    ready["503"]["description"] = json!(
        "Not ready: draining (shutting-down) or the database does not answer within 1 s \
         (storage-unavailable)"
    );
    let mut vda = vec![
        id_parameter(),
        json!({ "name": "Accept-Encoding", "in": "header", "schema": { "type": "string" },
                "description": "gzip is honoured" }),
    ];
    vda.extend([
        query(
            "manufacturer",
            "VDA 5050 manufacturer, 1-128 characters (default mmplan)",
            vda_text(),
        ),
        query(
            "serialNumber",
            "VDA 5050 serialNumber, 1-128 of A-Z a-z 0-9 _ . : - (default mm-1)",
            json!({ "type": "string", "pattern": "^[A-Za-z0-9_.:-]{1,128}$" }),
        ),
        query(
            "mapId",
            "mapId of every node, 1-128 characters (default workspace: the job's world frame)",
            vda_text(),
        ),
        query(
            "allowedDeviationXY",
            "Largest distance of an edge's NURBS from the planned path [m], 0.0001..1 (default 0.01)",
            json!({ "type": "number", "minimum": 0.0001, "maximum": 1.0 }),
        ),
        query(
            "allowedDeviationTheta",
            "allowedDeviationTheta of every node [rad], (0, pi] (default 0.01)",
            json!({ "type": "number", "exclusiveMinimum": 0.0,
                    "maximum": std::f64::consts::PI }),
        ),
    ]);
    let id_and_conditional = || {
        let mut p = vec![id_parameter()];
        p.extend(conditional());
        p
    };
    let mut trajectory_parameters = id_and_conditional();
    trajectory_parameters.push(query(
        "format",
        "json (default), csv or ros; else chosen by Accept",
        json!({ "enum": ["json", "csv", "ros"] }),
    ));
    trajectory_parameters.push(query(
        "rate_hz",
        "Sample every 1/rate_hz s from 0 to the plan's duration (the last sample at the end), \
         evaluated from the continuous motion; 1..1000 Hz, integer or real. Without it the \
         plan's stored samples.",
        json!({ "type": "number", "minimum": 1, "maximum": 1000 }),
    ));
    let mut plot_parameters = vec![
        id_parameter(),
        json!({ "name": "name", "in": "path", "required": true,
                "schema": { "enum": ["top-view.svg", "energy.svg", "motion.svg", "convergence.svg", "pareto.svg"] } }),
    ];
    plot_parameters.extend(conditional());
    json!({
      "/v1/jobs": {
        "post": {
          "summary": "Submit a job", "operationId": "submitJob",
          "parameters": [{ "name": "Idempotency-Key", "in": "header", "required": false,
                           "schema": { "type": "string", "minLength": 1, "maxLength": 255 },
                           "description": "Same key and body return the same job; same key with another body is 422" }],
          "requestBody": { "required": true, "content": { "application/json": {
              "schema": reference("JobDocument"), "example": example_job() } } },
          "responses": submit,
        },
        "get": {
          "summary": "List jobs, newest first", "operationId": "listJobs",
          "parameters": [
            query("status", "Only jobs in this state", state_enum),
            query("created_after", "RFC 3339 time", time.clone()),
            query("created_before", "RFC 3339 time", time.clone()),
            query("limit", "Page size 1..100 (default 20)",
                  json!({ "type": "integer", "minimum": 1, "maximum": 100 })),
            query("cursor", "next_cursor of the previous page",
                  json!({ "type": "string", "format": "uuid" })),
          ],
          "responses": list,
        },
      },
      "/v1/jobs/{id}": { "get": {
        "summary": "Job status and progress", "operationId": "getJob",
        "parameters": [id_parameter()],
        "responses": with(errors(&[400, 404, 500, 503]), "200",
                          json_answer("The job", reference("Job"))),
      }},
      "/v1/jobs/{id}/events": { "get": {
        "summary": "Server-Sent Events until the job ends", "operationId": "jobEvents",
        "parameters": [id_parameter()],
        "responses": with(errors(&[400, 404, 500, 503]), "200", json!({
          "description": "`status` events with the job resource on each change; the last, `end`, when it ended; `shutdown` when the server stops",
          "content": { "text/event-stream": {
              "schema": { "type": "string", "description": "Server-Sent Events; each event is a JobEvent (#/components/schemas/JobEvent): event status or end with the job resource as JSON in data, or shutdown or error with a text" },
              "x-item-schema": reference(JOB_EVENT),
          } },
        })),
      }},
      "/v1/jobs/{id}/cancel": { "post": {
        "summary": "Cancel a job (cooperative, within one optimizer iteration)",
        "operationId": "cancelJob", "parameters": [id_parameter()],
        "responses": with(with(errors(&[400, 404, 409, 500, 503]),
            "200", json_answer("A queued job, now cancelled", reference("Job"))),
            "202", json_answer("A running job, asked to stop", reference("Job"))),
      }},
      "/v1/jobs/{id}/plan": { "get": {
        "summary": "The plan of a succeeded job", "operationId": "getPlan",
        "parameters": id_and_conditional(),
        "responses": download("Stops, segments, energies, seed and solver version, feasibility",
                              reference("Plan")),
      }},
      "/v1/jobs/{id}/trajectory": { "get": {
        "summary": "The sampled trajectory (JSON, CSV or ROS JointTrajectory layout)",
        "operationId": "getTrajectory", "parameters": trajectory_parameters,
        "description": "The plan's stored samples, or with rate_hz the motion sampled every 1/rate_hz s from its continuous form. A rate_hz that is not a number is 400; one outside 1..1000 (or one giving more than 500000 samples) 422 with errors[].field rate_hz; 409 when the plan was stored before its continuous motion was kept.",
        "responses": trajectory,
      }},
      "/v1/jobs/{id}/motion": { "get": {
        "summary": "The continuous motion of the plan: per segment its path and time law",
        "operationId": "getMotion",
        "description": "Per segment its kind, task, start and duration, the path coefficients (quartic q(s) = q0 + p3 s² + p4 s³ + p5 s⁴ + p6 (−s² + 4s³ − 5s⁴ + 2s⁵), or the task line) and the time law s(t) (quadratic or a squared-speed profile), from which the state at any instant follows (docs/service.md). 404 for a plan stored before the motion was kept.",
        "parameters": id_and_conditional(),
        "responses": download("The continuous motion", reference("Motion")),
      }},
      "/v1/jobs/{id}/history": { "get": {
        "summary": "Convergence histories per stage and segment", "operationId": "getHistory",
        "parameters": id_and_conditional(),
        "responses": download("Convergence histories", reference("History")),
      }},
      "/v1/jobs/{id}/pareto": { "get": {
        "summary": "The energy–cycle-time curve stored with the plan", "operationId": "getPareto",
        "description": "For takt times from the fastest cycle the plan's paths allow upwards, the least energy found, with the plan's own point and the benchmark's. Only for jobs whose document asks for it (planner.pareto_points > 0); others answer 404.",
        "parameters": id_and_conditional(),
        "responses": download("The curve", reference("ParetoCurve")),
      }},
      "/v1/jobs/{id}/plots/{name}": { "get": {
        "summary": "An SVG plot of a succeeded job, rendered when it was planned",
        "operationId": "getPlot",
        "description": "top-view.svg: workspace, walls, obstacles, tasks, the platform footprint at every stop, centre and wheel paths. energy.svg: cumulative energy over time, arm and platform (an optimizer job also draws its benchmark plan). motion.svg: joint rates, platform speed and yaw rate, platform acceleration and yaw acceleration over time, with each limit the robot document states (robot.limits) drawn and the unbounded ones named. convergence.svg: optimizer jobs only (a benchmark job answers 404). pareto.svg: the energy–cycle-time curve, for jobs that ask for it (planner.pareto_points; others answer 404). A plot that could not be drawn answers 404 with type urn:mmplan:problem:plot-not-rendered and the reason; the job itself still succeeded.",
        "parameters": plot_parameters,
        "responses": plot,
      }},
      "/v1/jobs/{id}/vda5050": { "get": {
        "summary": "The plan as a VDA 5050 2.0.0 order", "operationId": "getVda5050Order",
        "description": "Generated per request: a fresh headerId and timestamp, orderId = the job id, orderUpdateId 0. A node at the start and after every platform move, an edge per platform move with its path as a NURBS within allowedDeviationXY, arm motions as HARD-blocking actions (mmplan.armTrajectory) and the timed platform motion as edge actions (mmplan.platformTrajectory). Not cacheable (Cache-Control: no-store). An unknown parameter or a non-number is 400; a value breaking its rule 422 with errors[].field naming the parameter.",
        "parameters": vda,
        "responses": with(errors(&[400, 404, 409, 422, 500, 503]), "200",
                          json_answer("The order", reference("Vda5050Order"))),
      }},
      "/v1/metrics/energy": { "get": {
        "summary": "Energy aggregates over a time window", "operationId": "energyMetrics",
        "parameters": [
          query("from", "RFC 3339, inclusive", time.clone()),
          query("to", "RFC 3339, exclusive", time),
          query("planner", "Only this planner", json!({ "type": "string" })),
        ],
        "responses": with(errors(&[400, 500, 503]), "200", json_answer(
            "Aggregates over succeeded jobs (also as SQL view energy_dashboard)",
            reference("EnergyReport"))),
      }},
      "/livez": { "get": { "summary": "Liveness", "operationId": "livez",
        "responses": { "200": json_answer("Alive", reference("Health")) } } },
      "/readyz": { "get": { "summary": "Readiness: accepting jobs and the database answers",
        "operationId": "readyz", "responses": ready } },
      "/metrics": { "get": { "summary": "Prometheus metrics", "operationId": "metrics",
        "responses": { "200": { "description": "Prometheus text format",
            "content": { "text/plain": { "schema": { "type": "string" } } } } } } },
      "/": { "get": {
        "summary": "The dashboard: recent jobs, fleet energy, a job's plots and downloads",
        "operationId": "dashboard",
        "responses": { "200": { "description": "One self-contained HTML page (inline CSS and JS, Content-Security-Policy); its own requests send the bearer token typed into it",
            "content": { "text/html": { "schema": { "type": "string" } } } } } } },
    })
}

const AUTH_TEXT: &str = "Access control: bearer tokens (`Authorization: Bearer <token>`), each \
with a role: `submit` (submit and cancel jobs, read its own jobs and their results; other \
clients' jobs answer 404), `read` (read every job and the energy metrics), `admin` \
(everything). It is off by default on a loopback address without configured tokens and on \
whenever the service binds another address. `/livez`, `/readyz` and `/metrics` are public. \
Each caller is rate limited (429 with Retry-After).";

/// Operations on paths that need no token.
const PUBLIC: [&str; 4] = ["/livez", "/readyz", "/metrics", "/"];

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
    let mut doc = serde_json::to_value(Components::openapi()).expect("the document is JSON");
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
    let mut paths = paths();
    for (path, ops) in paths.as_object_mut().expect("paths").iter_mut() {
        for (method, op) in ops.as_object_mut().expect("operations").iter_mut() {
            if PUBLIC.contains(&path.as_str()) {
                op["security"] = json!([]);
                op["description"] =
                    json!("Public: no token and no rate limit, also while access control is on.");
                continue;
            }
            let responses = op["responses"].as_object_mut().expect("responses");
            let mut unauthorized =
                problem("Missing or invalid bearer token (only while access control is on)");
            unauthorized["headers"] = json!({ "WWW-Authenticate": {
                "schema": { "type": "string" },
                "description": "Bearer realm=\"mmplan\" (with error=\"invalid_token\" for a wrong token)",
            }});
            responses.insert("401".into(), unauthorized);
            if method == "post" || path == "/v1/metrics/energy" {
                responses.insert(
                    "403".into(),
                    problem("The token's role does not allow this request"),
                );
            }
            let mut limited = problem(
                "The caller's rate limit is exhausted (per token; per client IP without one)",
            );
            limited["headers"] = retry_after("Seconds until a request is allowed again");
            responses.insert("429".into(), limited);
        }
    }
    doc["paths"] = paths;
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

/// The document as written to `openapi/openapi.json`: pretty JSON with a final newline.
pub fn document_text() -> String {
    let mut text = serde_json::to_string_pretty(&document()).expect("the document is JSON");
    text.push('\n');
    text
}
