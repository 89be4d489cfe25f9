//! The job an MES submits: the JSON document ([`JobDocument`] and its parts), its validation
//! into the domain types ([`Job`], [`Task`], [`Workspace`], ...), and the limits a service
//! applies. Field reference: `docs/job-document.md`.

mod canonical;
mod document;
mod domain;
mod footprint;
mod limits;
mod parts;
mod precedence;
mod reach;
mod validate;

#[cfg(test)]
mod order_tests;
#[cfg(test)]
mod validate_tests;

pub use document::{
    DEFAULT_APPROACH_DISTANCE_M, DEFAULT_CLEARANCE_M, DEFAULT_WALL_THICKNESS_M, EndDoc,
    JobDocument, ObstacleDoc, PlannerOptionsDoc, StartDoc, TaskDoc, WorkspaceDoc,
};
pub use domain::{
    BoxObstacle, Durations, InitialSolution, Job, Objective, OnTimeBudget, PlannerKind,
    PlannerOptions, Stage1Cost, Task, TaskOrder, Workspace, collision_world,
};
pub use limits::{
    GEOMETRY_TOLERANCE_M, MAX_CLEARANCE_M, MAX_CYCLE_TIME_S, MAX_ITERATIONS, MAX_OBSTACLES,
    MAX_PARETO_POINTS, MAX_TASKS, MAX_TIME_BUDGET_S, SAMPLES_PER_SEGMENT,
};
pub use parts::MAX_APPROACH_DISTANCE_M;
pub use precedence::Precedence;
pub use validate::{JobError, JobLimits, default_robot};
