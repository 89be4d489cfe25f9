//! The representations of a succeeded job: the plan, its trajectory, motion, histories and
//! Pareto curve, the plots and the VDA 5050 order, each rendered once from the job's plan
//! record and served from the download cache with content negotiation.

pub mod download_cache;
pub(super) mod negotiate;
pub(super) mod plots;
pub(super) mod results;
pub(super) mod vda5050;
