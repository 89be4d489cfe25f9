//! mmplan — energy-optimal motion planning for a mobile manipulator.
//!
//! The numerical core (`robot`, `kinematics`, `dynamics`) follows the Model/Data split of
//! Pinocchio: an immutable [`robot::RobotModel`] shared by `Arc`, a [`robot::RobotData`]
//! scratch workspace allocated once, and algorithms as free functions that fill it.
//!
//! Equation numbers such as (3.6) refer to `shared/spec/thesis.txt` (J. Beuman, 2020);
//! "NOTES n" refers to item n of `shared/spec/NOTES.md`.

pub mod app;
pub mod auth;
pub mod cli;
pub mod collision;
pub mod config;
pub mod dynamics;
pub mod fleet;
pub mod http;
pub mod job;
pub mod jobs;
pub mod kinematics;
pub mod math;
pub mod optimize;
pub mod planning;
pub mod plots;
pub mod render;
pub mod robot;
pub mod store;
pub mod trajectory;
pub mod validation;
