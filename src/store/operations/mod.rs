//! What the service does with its jobs in the database: the queue and its leases, results,
//! lookups and cancellation, energy metrics, and the conversion of results stored in an
//! earlier format.

pub(super) mod jobs;
pub(super) mod legacy;
pub(super) mod metrics;
pub(super) mod queue;
#[cfg(test)]
mod queue_tests;
pub(super) mod results;
