//! mmplan — energy-optimal motion planning for a mobile manipulator.
//!
//! The numerical core (`robot`, `kinematics`, `dynamics`) follows the Model/Data split of
//! Pinocchio: an immutable [`robot::RobotModel`] shared by `Arc`, a [`robot::RobotData`]
//! scratch workspace allocated once, and algorithms as free functions that fill it.
//!
//! The planning core builds without the service (`cargo build --lib --no-default-features`);
//! the modules of the service — `app`, `auth`, `config`, `http`, `runner`, `store` — need the
//! default feature `service`. Dependencies run one way: the service uses the core, the core
//! never the service.
//!
//! Equation numbers such as (3.6) refer to `shared/spec/thesis.txt` (J. Beuman, 2020);
//! "NOTES n" refers to item n of `shared/spec/NOTES.md`.

#[cfg(feature = "service")]
pub mod app;
#[cfg(feature = "service")]
pub mod auth;
pub mod cli;
pub mod collision;
#[cfg(feature = "service")]
pub mod config;
pub mod dynamics;
pub mod fleet;
#[cfg(feature = "service")]
pub mod http;
pub mod job;
pub mod kinematics;
pub mod math;
pub mod optimize;
pub mod planning;
pub mod plots;
pub mod render;
pub mod robot;
#[cfg(feature = "service")]
pub mod runner;
#[cfg(feature = "service")]
pub mod store;
pub mod trajectory;
pub mod validation;
