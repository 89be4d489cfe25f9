#!/usr/bin/env python3
"""Writes openapi.json (OpenAPI 3.1) next to this script. Edit here, run, commit both.
The test tests/openapi.rs checks the document against the router and live responses."""
import json, os

def ref(name): return {"$ref": f"#/components/schemas/{name}"}
def nullable(schema): return {"anyOf": [schema, {"type": "null"}]}
num = {"type": "number"}
def arr(items, n=None):
    s = {"type": "array", "items": items}
    if n: s.update(minItems=n, maxItems=n)
    return s
def obj(props, required=None, extra=False):
    return {"type": "object", "properties": props, "required": required if required is not None else list(props), "additionalProperties": extra}

PROBLEM = {"description": "Problem details (RFC 9457)", "content": {"application/problem+json": {"schema": ref("Problem")}}}
def problems(*codes): return {str(c): PROBLEM for c in codes}
UNAUTHORIZED = {**PROBLEM, "description": "Missing or invalid bearer token (only while access control is on)",
                "headers": {"WWW-Authenticate": {"schema": {"type": "string"}, "description": "Bearer realm=\"mmplan\" (with error=\"invalid_token\" for a wrong token)"}}}
FORBIDDEN = {**PROBLEM, "description": "The token's role does not allow this request"}
RATE_LIMITED = {**PROBLEM, "description": "The caller's rate limit is exhausted (per token; per client IP without one)",
                "headers": {"Retry-After": {"schema": {"type": "integer", "minimum": 1}, "description": "Seconds until a request is allowed again"}}}
def secured(op, forbidden=False):
    """An operation that needs a bearer token while access control is on."""
    op["responses"]["401"] = UNAUTHORIZED
    if forbidden: op["responses"]["403"] = FORBIDDEN
    op["responses"]["429"] = RATE_LIMITED
    return op
def public(op):
    op["security"] = []
    op["description"] = "Public: no token and no rate limit, also while access control is on."
    return op
def json_body(desc, schema, headers=None):
    r = {"description": desc, "content": {"application/json": {"schema": schema}}}
    if headers: r["headers"] = headers
    return r
ID = {"name": "id", "in": "path", "required": True, "schema": {"type": "string", "format": "uuid"}, "description": "Job id (UUID v7)"}
ETAG = {"ETag": {"schema": {"type": "string"}, "description": "Strong ETag of the representation"}}
COND = [{"name": "If-None-Match", "in": "header", "schema": {"type": "string"}},
        {"name": "Accept-Encoding", "in": "header", "schema": {"type": "string"}, "description": "gzip is honoured"}]
NOT_MODIFIED = {"304": {"description": "Not modified (If-None-Match matched)", "headers": ETAG}}
def download(desc, schema):
    return {"200": json_body(desc, schema, ETAG), **NOT_MODIFIED, **problems(400, 404, 409)}

progress = obj({"stage": {"type": "string"}, "segment": nullable({"type": "integer", "minimum": 1}),
                "segments": nullable({"type": "integer", "minimum": 1}), "iteration": {"type": "integer", "minimum": 0},
                "best_cost": nullable(num), "evaluations": {"type": "integer", "minimum": 0}})
links = obj({k: {"type": "string"} for k in ["self", "events", "cancel", "plan", "trajectory", "history",
                                             "top_view_svg", "energy_svg", "convergence_svg", "vda5050"]})
failure = {"type": "object", "required": ["type", "detail"], "properties": {
    "type": {"enum": ["no-feasible-stop", "task-unplannable", "segment-unplannable", "infeasible-plan",
                      "time-budget-exceeded", "abandoned", "internal-error", "cycle-time-too-short"],
             "description": "What kind of failure: no platform stop serves a task; another reason a task or a "
                            "segment cannot be planned; a plan that fails the feasibility pass; the time budget; "
                            "attempts that did not finish; an error inside the service"},
    "detail": {"type": "string", "description": "The whole explanation in one line"},
    "task": {"type": "integer", "minimum": 0, "description": "0-based tasks[i] of the job document"},
    "check": {"type": "string", "description": "The blocking check: reach, joint_limits, singularity, clearance, "
                                               "path, energy_estimate for stops; a feasibility check "
                                               "(joint_limits, singularity, tipping, platform_collision, "
                                               "arm_collision, clearance, task_line) for plans"},
    "amount": {"type": "number", "description": "How far the check is missed, in unit"},
    "unit": {"type": "string", "description": "m, rad, N, or empty for σ_min"}}}
job = obj({
    "id": {"type": "string", "format": "uuid"},
    "state": {"enum": ["queued", "running", "succeeded", "failed", "cancelled"]},
    "planner": {"type": "string"}, "seed": {"type": "integer", "minimum": 0},
    "attempts": {"type": "integer", "minimum": 0}, "cancel_requested": {"type": "boolean"},
    "progress": nullable(ref("Progress")), "failure_reason": nullable({"type": "string"}),
    "failure": nullable(ref("JobFailure")),
    "created_at": {"type": "string", "format": "date-time"},
    "started_at": nullable({"type": "string", "format": "date-time"}),
    "finished_at": nullable({"type": "string", "format": "date-time"}),
    "updated_at": {"type": "string", "format": "date-time"},
    "owner": nullable({"type": "string", "description": "Name of the submitting token; null when access control was off"}),
    "links": ref("JobLinks")})
sample = obj({"segment": {"type": "integer", "minimum": 0}, "time_s": num,
              "platform_pose_world": arr(num, 3), "platform_velocity_world": arr(num, 3),
              "platform_acceleration_world": arr(num, 3), "q_rad": arr(num, 6), "qd_rad_s": arr(num, 6),
              "qdd_rad_s2": arr(num, 6), "power_arm_w": num, "power_platform_w": num})
duration = obj({"sec": {"type": "integer"}, "nanosec": {"type": "integer", "minimum": 0, "maximum": 999999999}})
point = obj({"positions": arr(num), "velocities": arr(num), "accelerations": arr(num), "effort": arr(num), "time_from_start": ref("RosDuration")})
joint_trajectory = obj({"header": obj({"stamp": ref("RosDuration"), "frame_id": {"type": "string"}}),
                        "joint_names": arr({"type": "string"}), "points": arr(ref("JointTrajectoryPoint"))})
energy = obj({"jobs": {"type": "integer", "minimum": 0}, "total_energy_j": num, "mean_energy_j": nullable(num),
              "arm_energy_j": num, "platform_energy_j": num, "arm_fraction": nullable(num),
              "jobs_with_benchmark": {"type": "integer", "minimum": 0}, "mean_saving": nullable(num),
              "mean_planning_s": nullable(num),
              "window": obj({"from": nullable({"type": "string"}), "to": nullable({"type": "string"}), "planner": nullable({"type": "string"})})})
problem = obj({"type": {"type": "string"}, "title": {"type": "string"}, "status": {"type": "integer", "minimum": 400, "maximum": 599},
               "detail": {"type": "string"}, "instance": {"type": "string"},
               "errors": arr(ref("FieldError")),
               "line": {"type": "integer", "minimum": 1, "description": "Line (from 1) where a malformed body stops being JSON"},
               "column": {"type": "integer", "minimum": 0, "description": "Column (from 1; 0 before the line's first character) where a malformed body stops being JSON"}},
              required=["type", "title", "status", "detail", "instance"])
field_error = obj({"field": {"type": "string"}, "rule": {"type": "string"}})
q = lambda name, desc, schema={"type": "string"}: {"name": name, "in": "query", "required": False, "schema": schema, "description": desc}

paths = {
  "/v1/jobs": {
    "post": {"summary": "Submit a job", "operationId": "submitJob",
      "parameters": [{"name": "Idempotency-Key", "in": "header", "required": False, "schema": {"type": "string", "minLength": 1, "maxLength": 255},
                      "description": "Same key and body return the same job; same key with another body is 422"}],
      "requestBody": {"required": True, "content": {"application/json": {"schema": ref("JobDocument")}}},
      "responses": {"202": json_body("Queued (or replayed, with Idempotent-Replayed: true)", ref("Job"),
                                     {"Location": {"schema": {"type": "string"}}}),
                    **problems(400, 413, 415, 422, 503)}},
    "get": {"summary": "List jobs, newest first", "operationId": "listJobs",
      "parameters": [q("status", "Only jobs in this state", {"enum": ["queued", "running", "succeeded", "failed", "cancelled"]}),
                     q("created_after", "RFC 3339 time"), q("created_before", "RFC 3339 time"),
                     q("limit", "Page size 1..100 (default 20)", {"type": "integer", "minimum": 1, "maximum": 100}),
                     q("cursor", "next_cursor of the previous page")],
      "responses": {"200": json_body("One page; `Link: <...>; rel=\"next\"` when there is another", ref("JobList"),
                                     {"Link": {"schema": {"type": "string"}}}), **problems(400)}}},
  "/v1/jobs/{id}": {"get": {"summary": "Job status and progress", "operationId": "getJob", "parameters": [ID],
      "responses": {"200": json_body("The job", ref("Job")), **problems(400, 404)}}},
  "/v1/jobs/{id}/events": {"get": {"summary": "Server-Sent Events until the job ends", "operationId": "jobEvents", "parameters": [ID],
      "responses": {"200": {"description": "`status` events with the Job JSON on each change; the last, `end`, when it ended; `shutdown` when the server stops",
                            "content": {"text/event-stream": {"schema": {"type": "string"}}}}, **problems(400, 404)}}},
  "/v1/jobs/{id}/cancel": {"post": {"summary": "Cancel a job (cooperative, within one optimizer iteration)", "operationId": "cancelJob", "parameters": [ID],
      "responses": {"200": json_body("A queued job, now cancelled", ref("Job")),
                    "202": json_body("A running job, asked to stop", ref("Job")), **problems(400, 404, 409)}}},
  "/v1/jobs/{id}/plan": {"get": {"summary": "The plan of a succeeded job", "operationId": "getPlan", "parameters": [ID, *COND],
      "responses": download("Stops, segments, energies, seed and solver version, feasibility", ref("Plan"))}},
  "/v1/jobs/{id}/trajectory": {"get": {"summary": "The sampled trajectory (JSON, CSV or ROS JointTrajectory layout)", "operationId": "getTrajectory",
      "parameters": [ID, *COND, q("format", "json (default), csv or ros; else chosen by Accept", {"enum": ["json", "csv", "ros"]})],
      "responses": {"200": {"description": "The trajectory", "headers": ETAG, "content": {
                        "application/json": {"schema": ref("TrajectoryTable")},
                        "text/csv": {"schema": {"type": "string"}, "description": "Header row, SI units in the column names"},
                        "application/vnd.ros.joint-trajectory+json": {"schema": ref("RosTrajectory")}}},
                    **NOT_MODIFIED, **problems(400, 404, 406, 409)}}},
  "/v1/jobs/{id}/history": {"get": {"summary": "Convergence histories per stage and segment", "operationId": "getHistory", "parameters": [ID, *COND],
      "responses": download("Convergence histories", ref("History"))}},
  "/v1/jobs/{id}/pareto": {"get": {"summary": "The energy–cycle-time curve stored with the plan", "operationId": "getPareto",
      "description": "For takt times from the fastest cycle the plan's paths allow upwards, the least energy found, with the plan's own "
                     "point and the benchmark's. Only for jobs whose document asks for it (planner.pareto_points > 0); others answer 404.",
      "parameters": [ID, *COND],
      "responses": download("The curve", ref("ParetoCurve"))}},
  "/v1/jobs/{id}/plots/{name}": {"get": {"summary": "An SVG plot of a succeeded job, rendered when it was planned", "operationId": "getPlot",
      "description": "top-view.svg: workspace, walls, obstacles, tasks, the platform footprint at every stop, centre and wheel paths. "
                     "energy.svg: cumulative energy over time, arm and platform (an optimizer job also draws its benchmark plan). "
                     "convergence.svg: optimizer jobs only (a benchmark job answers 404). pareto.svg: the energy–cycle-time curve, for jobs "
                     "that ask for it (planner.pareto_points). A plot that could not be drawn answers 404 "
                     "with type urn:mmplan:problem:plot-not-rendered and the reason; the job itself still succeeded.",
      "parameters": [ID, {"name": "name", "in": "path", "required": True, "schema": {"enum": ["top-view.svg", "energy.svg", "convergence.svg", "pareto.svg"]}}, *COND],
      "responses": {"200": {"description": "The plot", "headers": ETAG, "content": {"image/svg+xml": {"schema": {"type": "string"}}}},
                    **NOT_MODIFIED, **problems(400, 404, 409)}}},
  "/v1/jobs/{id}/vda5050": {"get": {"summary": "The plan as a VDA 5050 2.0.0 order", "operationId": "getVda5050Order",
      "description": "Generated per request: a fresh headerId and timestamp, orderId = the job id, orderUpdateId 0. A node at the start and "
                     "after every platform move, an edge per platform move with its path as a NURBS within allowedDeviationXY, arm motions "
                     "as HARD-blocking actions (mmplan.armTrajectory) and the timed platform motion as edge actions (mmplan.platformTrajectory). "
                     "Not cacheable (Cache-Control: no-store). An unknown parameter or a non-number is 400; a value breaking its rule 422 "
                     "with errors[].field naming the parameter.",
      "parameters": [ID, {"name": "Accept-Encoding", "in": "header", "schema": {"type": "string"}, "description": "gzip is honoured"},
                     q("manufacturer", "VDA 5050 manufacturer, 1-128 characters (default mmplan)"),
                     q("serialNumber", "VDA 5050 serialNumber, 1-128 of A-Z a-z 0-9 _ . : - (default mm-1)"),
                     q("mapId", "mapId of every node, 1-128 characters (default workspace: the job's world frame)"),
                     q("allowedDeviationXY", "Largest distance of an edge's NURBS from the planned path [m], 0.0001..1 (default 0.01)", {"type": "number"}),
                     q("allowedDeviationTheta", "allowedDeviationTheta of every node [rad], (0, pi] (default 0.01)", {"type": "number"})],
      "responses": {"200": json_body("The order", ref("Vda5050Order")), **problems(400, 404, 409, 422)}}},
  "/v1/metrics/energy": {"get": {"summary": "Energy aggregates over a time window", "operationId": "energyMetrics",
      "parameters": [q("from", "RFC 3339, inclusive"), q("to", "RFC 3339, exclusive"), q("planner", "Only this planner")],
      "responses": {"200": json_body("Aggregates over succeeded jobs (also as SQL view energy_dashboard)", ref("EnergyMetrics")), **problems(400)}}},
  "/livez": {"get": {"summary": "Liveness", "operationId": "livez", "responses": {"200": json_body("Alive", ref("Health"))}}},
  "/readyz": {"get": {"summary": "Readiness (fails while draining)", "operationId": "readyz",
      "responses": {"200": json_body("Ready", ref("Health")), **problems(503)}}},
  "/metrics": {"get": {"summary": "Prometheus metrics", "operationId": "metrics",
      "responses": {"200": {"description": "Prometheus text format", "content": {"text/plain": {"schema": {"type": "string"}}}}}}},
  "/": {"get": {"summary": "The dashboard: recent jobs, fleet energy, a job's plots and downloads", "operationId": "dashboard",
      "responses": {"200": {"description": "One self-contained HTML page (inline CSS and JS, Content-Security-Policy); its own requests send the bearer token typed into it",
                            "content": {"text/html": {"schema": {"type": "string"}}}}}}},
}

# Writes need a submit or admin token, fleet-wide reads a read or admin token (403 otherwise);
# every other /v1 read takes any token, and a submit token sees only its own jobs (404 for others).
for path, ops in paths.items():
    for method, op in ops.items():
        if path in ("/livez", "/readyz", "/metrics", "/"): public(op)
        else: secured(op, forbidden=(method == "post" or path == "/v1/metrics/energy"))

AUTH_TEXT = ("Access control: bearer tokens (`Authorization: Bearer <token>`), each with a role: `submit` (submit and cancel jobs, "
             "read its own jobs and their results; other clients' jobs answer 404), `read` (read every job and the energy metrics), "
             "`admin` (everything). It is off by default on a loopback address without configured tokens and on whenever the "
             "service binds another address. `/livez`, `/readyz` and `/metrics` are public. Each caller is rate limited "
             "(429 with Retry-After).")

doc = {"openapi": "3.1.0",
  "info": {"title": "mmplan planning service", "version": "1.0.0",
           "description": "Energy-optimal planning jobs for a mobile manipulator. Every error is application/problem+json (RFC 9457). " + AUTH_TEXT},
  "jsonSchemaDialect": "https://json-schema.org/draft/2020-12/schema",
  "paths": paths,
  "security": [{"bearerAuth": []}],
  "components": {
   "securitySchemes": {"bearerAuth": {"type": "http", "scheme": "bearer",
                                      "description": "An opaque token; the service keeps only its SHA-256 (`mmplan token hash`)."}},
   "schemas": {
    "JobDocument": {"type": "object", "description": "The job document of the planner (tasks, robot, planner options, seed); validated by the engine, unknown fields rejected"},
    "Job": job, "JobLinks": links, "JobFailure": failure, "Progress": progress,
    "JobList": obj({"jobs": arr(ref("Job")), "next_cursor": nullable({"type": "string"})}),
    "ParetoCurve": obj({
        "points": arr(obj({"cycle_time_s": {**num, "description": "Takt time allowed [s]"},
                           "duration_s": {**num, "description": "Duration of the plan found for it [s]"},
                           "energy_j": {**num, "description": "Its energy [J]"}})),
        "fastest_cycle_s": {**num, "description": "Fastest cycle the robot's limits allow on the plan's paths [s]"},
        "plan_duration_s": num, "plan_energy_j": num,
        "benchmark_duration_s": num, "benchmark_energy_j": num},
        required=["points", "fastest_cycle_s", "plan_duration_s", "plan_energy_j"]),
    "Plan": {"type": "object", "description": "Stops, segments, energies (arm, platform, total, per segment, vs benchmark, saving), seed, solver version, feasibility report"},
    "History": {"type": ["object", "array"], "description": "Convergence histories per stage and segment"},
    "TrajectoryTable": obj({"joint_names": arr({"type": "string"}, 6), "samples": arr(ref("TrajectorySample"))}),
    "TrajectorySample": sample,
    "RosTrajectory": obj({"arm": ref("JointTrajectory"), "platform": ref("JointTrajectory")}),
    "JointTrajectory": joint_trajectory, "JointTrajectoryPoint": point, "RosDuration": duration,
    "Vda5050Order": {"type": "object", "description": "VDA 5050 2.0.0 order (json_schemas/order.schema of the standard)",
                     "required": ["headerId", "timestamp", "version", "manufacturer", "serialNumber", "orderId", "orderUpdateId", "nodes", "edges"],
                     "properties": {"headerId": {"type": "integer", "minimum": 0}, "timestamp": {"type": "string"}, "version": {"const": "2.0.0"},
                                    "manufacturer": {"type": "string"}, "serialNumber": {"type": "string"}, "orderId": {"type": "string"},
                                    "orderUpdateId": {"type": "integer", "minimum": 0}, "nodes": arr({"type": "object"}), "edges": arr({"type": "object"})},
                     "additionalProperties": False},
    "EnergyMetrics": energy, "Problem": problem, "FieldError": field_error,
    "Health": obj({"status": {"enum": ["ok", "ready"]}})}}}

with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "openapi.json"), "w") as f:
    json.dump(doc, f, indent=2)
    f.write("\n")
