//! The job resource: submission, lists with pagination, lookup, cancellation and the event
//! stream of one job.

pub(super) mod endpoints;
pub(super) mod events;
pub(super) mod pagination;
pub(super) mod resource;
