//! Planning: from a validated job to a complete, timed, checked plan. The benchmark planner
//! of Section 5.1 lives here; the optimizer builds its plans from the same pieces.

mod assemble;
mod benchmark;
mod continuous;
mod control;
pub mod estimate;
mod failure;
mod feasibility;
mod job_pool;
mod motion_limits;
pub mod optimized;
mod plan;
mod planner;
mod pose_check;
mod rate;
mod reach_cache;
mod reach_map;
mod relabel;
mod route;
pub mod sequence;
mod stop_search;
mod stops;
mod takt;
mod tally;
#[cfg(test)]
mod test_jobs;
mod time_scaling;
mod topp;

pub use assemble::{PlanError, assemble_plan};
pub use benchmark::{BenchmarkRules, benchmark_segments, plan_benchmark};
pub use continuous::{
    CLEARANCE_REPORT_CAP_M, MAX_REFINEMENTS, SegmentCertificate, SegmentSweep, SweepBounds,
    TIGHTNESS_M,
};
pub use control::{PlanControl, Progress, ProgressSink, Stage};
pub use failure::{BlockingCheck, FailureKind, PlanFailureReport};
pub use feasibility::{BoundaryStart, Check, FeasibilityReport, Violation, check_samples};
pub use job_pool::JobPool;
pub use motion_limits::{RateBound, certify_rates, rate_bound, state_excess};
pub use optimized::{OptimizedPlan, plan_optimized};
pub use plan::{EnergyTotals, Plan, PlanSummary, SegmentEnergy, Stop};
pub use planner::{BenchmarkComparison, PlanResult, energy_saving, plan};
pub use pose_check::{PoseCheck, straight_move_is_clear};
pub use rate::{
    LINE_CARRY_STEPS, MAX_RATE_HZ, MAX_RATE_SAMPLES, MIN_RATE_HZ, RateError, SampleRate,
    plan_at_rate, sample_at_instants, sample_at_rate, sample_segments_at_rate,
};
pub use reach_map::{ReachCell, ReachSlice, model_hash, reach_slices};
pub use relabel::{relabel_error, relabel_history, relabel_plan, relabel_text};
pub use route::{ROUTE_MARGIN_M, Router, platform_route};
pub use stop_search::{NoStop, map_stops};
pub use stops::{
    LINE_CHECK_POINTS, TaskConfiguration, TaskConfigurationError, TaskMargins, check_task_line,
    choose_task_configuration, task_arm_segments,
};
pub use takt::{
    Allocation, DurationLaws, ParetoCurve, ParetoPoint, allocate, apply, duration_laws,
    fastest_cycle_s, pareto_curve, pareto_for, retime,
};
pub use time_scaling::{
    LIMIT_USE, ScalingError, TIMING_SAMPLES, min_time_scale, q_hints, scaled, stretch_all,
    stretch_to_limits,
};
pub use topp::{ToppError, time_optimal_all, time_optimal_law};
