//! Every limit a job document is checked against, defined once. A service may lower the
//! count limits per job with [`super::JobLimits`]; the defaults are these constants.

use std::ops::RangeInclusive;

/// Most tasks a job may have (the default of [`super::JobLimits::max_tasks`]).
pub const MAX_TASKS: usize = 64;
/// Most obstacles a job may have (the default of [`super::JobLimits::max_obstacles`]).
pub const MAX_OBSTACLES: usize = 256;
/// Largest wall-clock budget of a job [s].
pub const MAX_TIME_BUDGET_S: f64 = 3600.0;
/// Admissible samples per trajectory segment.
pub const SAMPLES_PER_SEGMENT: RangeInclusive<usize> = 11..=2001;
/// Largest admissible `planner.clearance_m` [m].
pub const MAX_CLEARANCE_M: f64 = 0.5;
/// Admissible iteration caps n_max of an optimization.
pub const MAX_ITERATIONS: RangeInclusive<u32> = 1..=100_000;
/// How far a footprint may lie outside the workspace, or a task beyond reach, and still
/// count as inside or reachable: rounding of the geometry [m].
pub const GEOMETRY_TOLERANCE_M: f64 = 1e-9;
/// Largest admissible `planner.cycle_time_s` [s]: a day.
pub const MAX_CYCLE_TIME_S: f64 = 86_400.0;
/// Most points of the energy–cycle-time curve a job may ask for.
pub const MAX_PARETO_POINTS: u32 = 50;
