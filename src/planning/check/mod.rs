//! The checks of a plan: the feasibility pass over its samples, the continuous certificates
//! between them (clearance, limits, singularity margin), the tally of what fails, and the
//! sampled check of one segment that the planners rank candidates by.

pub(super) mod continuous;
pub(super) mod feasibility;
pub(super) mod kind;
pub(super) mod report;
pub(super) mod segment;
pub(super) mod tally;
