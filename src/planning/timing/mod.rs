//! The motion in time: time scaling to the robot's motion limits, time-optimal laws (TOPP),
//! durations within a takt time and the energy–cycle-time curve, and the sampling of a plan
//! at a rate.

pub(super) mod motion_limits;
pub(super) mod pareto;
pub(super) mod rate;
pub(super) mod scaling;
pub(super) mod takt;
pub(super) mod topp;
