//! Planning: from a validated job to a complete, timed, checked plan. The benchmark planner
//! of Section 5.1 lives here; the optimizer builds its plans from the same pieces.

mod assemble;
mod benchmark;
mod feasibility;
pub mod optimized;
mod plan;
mod result;
mod stops;

pub use assemble::{PlanError, assemble_plan};
pub use benchmark::{BenchmarkRules, benchmark_segments, plan_benchmark};
pub use feasibility::{Check, FeasibilityReport, Violation, check_samples};
pub use optimized::{OptimizedPlan, PlanControl, Progress, ProgressSink, plan_optimized};
pub use plan::{Plan, PlanSummary, SegmentEnergy, Stop};
pub use result::{PlanResult, plan};
pub use stops::{
    TaskConfiguration, TaskConfigurationError, check_task_line, choose_task_configuration,
    task_arm_segments,
};
