//! Schemas of values the planning core reports, whose types carry no schema of their own:
//! the progress of a running job and the failure object of a failed one.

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
