//! Command-line front ends. Each subcommand lives in its own module; `main.rs` only parses
//! arguments and dispatches.

pub mod model;
pub mod plan;
pub mod reproduce;
pub mod token;
