//! Planning jobs: the [`engine::PlanEngine`] seam, the trajectory table and its renderings,
//! job ids, and the worker pool that runs queued jobs on rayon.

pub mod artifacts;
pub mod dispatch;
pub mod engine;
mod id;
pub mod planner_engine;
pub mod progress;
pub mod thread_priority;
pub mod trajectory;
pub mod trajectory_format;
pub mod worker;

pub use id::{BadJobId, JobId};
