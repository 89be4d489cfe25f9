//! Command-line front ends of the planning core (`mmplan model`, `plan`, `pareto`, `reproduce`; `serve`
//! and `token` belong to the service, in `app` and `auth::command`). `main.rs` only parses
//! arguments and dispatches.

pub mod model;
pub mod pareto;
pub mod plan;
pub mod reproduce;
