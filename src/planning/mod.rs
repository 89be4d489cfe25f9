//! Planning: from a validated job to a complete, timed, checked plan. The benchmark planner
//! of Section 5.1 lives here; the optimizer builds its plans from the same pieces.

mod assemble;
mod benchmark;
mod check;
mod control;
mod error;
pub mod estimate;
mod failure;
mod job_pool;
pub mod optimized;
mod plan;
mod planner;
mod reach;
mod relabel;
mod result;
mod route;
pub mod sequence;
#[cfg(test)]
mod test_jobs;
mod timing;

pub use assemble::assemble_plan;
pub use benchmark::{BenchmarkRules, benchmark_segments, plan_benchmark, plan_benchmark_with};
pub use check::continuous::{
    CLEARANCE_REPORT_CAP_M, MAX_REFINEMENTS, SegmentCertificate, SegmentSweep, SweepBounds,
    TIGHTNESS_M,
};
pub use check::feasibility::{BoundaryStart, check_samples};
pub use check::kind::Check;
pub use check::report::{FeasibilityReport, Violation};
pub use check::segment::{SegmentCheck, check_segment};
pub use control::{PlanControl, Progress, ProgressSink, Stage};
pub use error::{BlockingCheck, PlanError};
pub use failure::{FailureKind, JobFailure};
pub use job_pool::JobPool;
pub use optimized::{OptimizedPlan, plan_optimized};
pub use plan::{EnergyTotals, Plan, PlanSummary, SegmentEnergy, Stop};
pub use planner::plan;
pub use reach::map::{ReachCell, ReachSlice, model_hash};
pub use reach::maps::{ReachMaps, SLICES_KEPT};
pub use reach::stop_search::{NoStop, map_stops};
pub use reach::stops::{
    LINE_CHECK_POINTS, TaskConfiguration, TaskConfigurationError, TaskMargins, check_task_line,
    choose_task_configuration, task_arm_segments,
};
pub use relabel::{relabel_error, relabel_history, relabel_plan, relabel_text};
pub use result::{BenchmarkComparison, PlanResult, energy_saving};
pub use route::pose_check::{PoseCheck, straight_move_is_clear};
pub use route::router::{ROUTE_MARGIN_M, Router, platform_route};
pub use timing::motion_limits::{RateBound, certify_rates, rate_bound, state_excess};
pub use timing::pareto::{ParetoCurve, ParetoPoint};
pub use timing::rate::{
    LINE_CARRY_STEPS, MAX_RATE_HZ, MAX_RATE_SAMPLES, MIN_RATE_HZ, RateError, SampleRate,
    plan_at_rate, sample_at_instants, sample_at_rate, sample_segments_at_rate,
};
pub use timing::scaling::{
    LIMIT_USE, ScalingError, TIMING_SAMPLES, min_time_scale, q_hints, scaled, stretch_all,
    stretch_to_limits,
};
pub use timing::takt::{
    Allocation, DurationLaws, allocate, apply, duration_laws, fastest_cycle_s, pareto_curve,
    pareto_for, retime, retime_within,
};
pub use timing::topp::{ToppError, time_optimal_all, time_optimal_law};
