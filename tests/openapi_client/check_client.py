"""Drives a running mmplan service through the Python client generated from
openapi/openapi.json (package `mmplan_client`, on PYTHONPATH), and through nothing else:
submits thesis case 1 to the optimizer with a small iteration cap (60: some segments converge,
some stall, the others reach the cap) and an energy–cycle-time curve, polls the job until it
has succeeded, then reads and checks its plan, convergence histories, trajectory, curve, plots
and event stream, and the problem an unknown job answers with. Run by .ci/openapi-client;
exits non-zero on the first check that fails."""

import argparse
import json
import sys
import time
import uuid

import httpx

from mmplan_client import AuthenticatedClient
from mmplan_client.api.default import (
    get_history,
    get_job,
    get_pareto,
    get_plan,
    get_plot,
    get_trajectory,
    job_events,
    submit_job,
)
from mmplan_client.models import (
    GetPlotName,
    GetTrajectoryFormat,
    History,
    Job,
    JobDocument,
    JobState,
    ParetoCurve,
    Plan,
    Problem,
    TrajectoryTable,
)

# Kinds of a termination reason (`kind` of `termination`).
KINDS = {"converged", "stalled", "iteration_cap", "time_budget", "cancelled"}
ENDED = {JobState.SUCCEEDED, JobState.FAILED, JobState.CANCELLED}
# The built-in robot's limits the energy–cycle-time curve needs: joint velocities [rad/s],
# joint torques [N·m], platform speed [m/s], acceleration [m/s²], yaw rate [rad/s] and yaw
# acceleration [rad/s²].
LIMITS = {
    "platform_speed_m_s": 1.0,
    "platform_acceleration_m_s2": 1.0,
    "platform_yaw_rate_rad_s": 1.0,
    "platform_yaw_acceleration_rad_s2": 2.0,
    "joint_velocity_rad_s": [2.0, 2.0, 2.0, 3.0, 3.0, 3.0],
    "joint_torque_n_m": [10.0, 30.0, 12.0, 3.0, 3.0, 2.0],
}


def check(condition, what):
    if not condition:
        raise AssertionError(what)


def ok(response, status, model, what):
    """The parsed body of `response`, which must have `status` and parse as `model`."""
    check(
        response.status_code == status,
        f"{what}: status {response.status_code}, expected {status}: {response.content[:300]!r}",
    )
    check(
        isinstance(response.parsed, model),
        f"{what}: parsed as {type(response.parsed).__name__}, expected {model.__name__}",
    )
    return response.parsed


def job_document(job_path, robot_path, iterations, points):
    with open(job_path) as f:
        doc = json.load(f)
    with open(robot_path) as f:
        robot = json.load(f)
    robot["limits"] = LIMITS
    doc["robot"] = robot
    doc["planner"].update(
        {"kind": "optimized", "seed": 1, "max_iterations": iterations, "pareto_points": points}
    )
    return JobDocument.from_dict(doc)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--base-url", required=True)
    parser.add_argument("--token", required=True)
    parser.add_argument("--job", required=True, help="job document (thesis case 1)")
    parser.add_argument("--robot", required=True, help="robot model (`mmplan model`)")
    parser.add_argument("--iterations", type=int, default=60)
    parser.add_argument("--points", type=int, default=3)
    parser.add_argument("--timeout-s", type=float, default=90.0)
    args = parser.parse_args()

    client = AuthenticatedClient(
        base_url=args.base_url,
        token=args.token,
        raise_on_unexpected_status=True,
        timeout=httpx.Timeout(30.0),
    )
    started = time.monotonic()
    body = job_document(args.job, args.robot, args.iterations, args.points)
    created = ok(
        submit_job.sync_detailed(client=client, body=body, idempotency_key=str(uuid.uuid4())),
        202,
        Job,
        "POST /v1/jobs",
    )
    job_id = created.id
    check(created.state == JobState.QUEUED, f"a new job is queued, not {created.state}")
    print(f"submitted job {job_id}: {created.planner}, seed {created.seed}")

    while True:
        job = ok(get_job.sync_detailed(job_id, client=client), 200, Job, "GET /v1/jobs/{id}")
        if job.state in ENDED:
            break
        check(time.monotonic() - started < args.timeout_s, f"job {job_id} still {job.state}")
        time.sleep(0.2)
    check(
        job.state == JobState.SUCCEEDED,
        f"job {job_id} {job.state}: {job.failure_reason}",
    )
    print(f"succeeded after {time.monotonic() - started:.1f} s (attempts {job.attempts})")

    plan = ok(get_plan.sync_detailed(job_id, client=client), 200, Plan, "GET /v1/jobs/{id}/plan")
    total = plan.summary.energy_j.total
    check(total > 0, f"plan energy {total} J")
    check(abs(plan.energy.arm_j + plan.energy.platform_j - total) < 1e-6 * total, "energy sums")
    check(plan.duration_s > 0 and len(plan.stops) == 3, "a plan of three stops with a duration")
    check(plan.feasible, "the plan is feasible")
    report = plan.optimization
    terminations = [report.stage1.termination] + [s.termination for s in report.segments]
    kinds = [str(t.kind) for t in terminations]
    check(all(k in KINDS for k in kinds), f"termination kinds {kinds}")
    for t in terminations:
        if t.kind == "converged":
            check(t.unchanged_iterations > 0, f"converged after {t.unchanged_iterations}")
        if t.kind == "stalled":
            check(t.iterations > 0, f"stalled over {t.iterations}")
    print(
        f"plan: {total:.3f} J over {plan.duration_s:.2f} s, saving {report.saving:.3f}, "
        f"stage 1 {kinds[0]}, segments {sorted(set(kinds[1:]))}"
    )

    history = ok(
        get_history.sync_detailed(job_id, client=client), 200, History, "GET /v1/jobs/{id}/history"
    )
    check(len(history.stage1) > 0, "a stage-1 history")
    check(len(history.segments) > 0, "stage-2 histories")
    check(all(len(s.entries) > 0 for s in history.segments), "every segment history has entries")
    print(
        f"history: stage 1 {len(history.stage1)} entries, {len(history.segments)} segment runs"
    )

    trajectory = ok(
        get_trajectory.sync_detailed(job_id, client=client, format_=GetTrajectoryFormat.JSON),
        200,
        TrajectoryTable,
        "GET /v1/jobs/{id}/trajectory",
    )
    times = [s.time_s for s in trajectory.samples]
    check(len(times) > 10, f"{len(times)} samples")
    check(all(b >= a for a, b in zip(times, times[1:])), "sample times do not decrease")
    check(abs(times[-1] - plan.duration_s) < 1e-6, "the last sample is at the plan's end")
    check(all(len(s.q_rad) == 6 for s in trajectory.samples), "six joint angles per sample")
    print(f"trajectory: {len(times)} samples over {times[-1]:.2f} s, {trajectory.joint_names}")

    curve = ok(
        get_pareto.sync_detailed(job_id, client=client), 200, ParetoCurve, "GET /v1/jobs/{id}/pareto"
    )
    check(len(curve.points) == args.points, f"{len(curve.points)} points of {args.points}")
    check(all(p.energy_j > 0 and p.cycle_time_s > 0 for p in curve.points), "curve points")
    check(curve.points[0].cycle_time_s >= curve.fastest_cycle_s - 1e-9, "from the fastest cycle")
    check(abs(curve.plan_energy_j - total) < 1e-6 * total, "the curve's plan point is the plan")
    print(
        "pareto: "
        + ", ".join(f"{p.cycle_time_s:.2f} s → {p.energy_j:.2f} J" for p in curve.points)
    )

    plots = {}
    for name in GetPlotName:
        svg = ok(
            get_plot.sync_detailed(job_id, name, client=client),
            200,
            str,
            f"GET /v1/jobs/{{id}}/plots/{name}",
        )
        check("<svg" in svg[:500] and svg.rstrip().endswith("</svg>"), f"{name} is an SVG")
        plots[str(name)] = len(svg)
    print(f"plots: {plots}")

    events = ok(
        job_events.sync_detailed(job_id, client=client), 200, str, "GET /v1/jobs/{id}/events"
    )
    check("event: end" in events, f"the event stream of an ended job ends: {events[:300]}")
    end = [b for b in events.split("\n\n") if "event: end" in b][0]
    data = "\n".join(l[len("data:") :].strip() for l in end.splitlines() if l.startswith("data:"))
    check(Job.from_dict(json.loads(data)).state == JobState.SUCCEEDED, "the end event's job")
    print("events: end event with the succeeded job")

    unknown = uuid.uuid4()
    problem = ok(get_job.sync_detailed(unknown, client=client), 404, Problem, "an unknown job")
    check(problem.status == 404 and problem.detail, "a problem with its detail")
    print(f"unknown job: {problem.status} {problem.title}")
    print(f"openapi client checks passed in {time.monotonic() - started:.1f} s")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"openapi client check failed: {e}", file=sys.stderr)
        sys.exit(1)
