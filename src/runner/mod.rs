//! Running jobs: the [`engine::PlanEngine`] seam between the service and the planner, the
//! worker that claims queued jobs and plans them on rayon, the registry of running jobs and
//! their progress, and the dispatcher loops.

pub mod dispatch;
pub mod engine;
pub mod planner_engine;
pub mod progress;
pub mod thread_priority;
pub mod worker;
