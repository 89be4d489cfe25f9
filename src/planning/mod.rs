//! Planning: from a validated job to a complete, timed, checked plan. The benchmark planner
//! of Section 5.1 lives here; the optimizer builds its plans from the same pieces.

mod assemble;
mod benchmark;
mod clearance;
mod control;
mod feasibility;
pub mod optimized;
mod plan;
mod planner;
mod route;
mod stops;

pub use assemble::{PlanError, assemble_plan};
pub use benchmark::{BenchmarkRules, benchmark_segments, plan_benchmark};
pub use clearance::{Clearance, straight_move_is_clear};
pub use control::{PlanControl, Progress, ProgressSink, Stage};
pub use feasibility::{BoundaryStart, Check, FeasibilityReport, Violation, check_samples};
pub use optimized::{OptimizedPlan, plan_optimized};
pub use plan::{Plan, PlanSummary, SegmentEnergy, Stop};
pub use planner::{BenchmarkComparison, PlanResult, energy_saving, plan};
pub use route::{Router, platform_route};
pub use stops::{
    TaskConfiguration, TaskConfigurationError, check_task_line, choose_task_configuration,
    task_arm_segments,
};
