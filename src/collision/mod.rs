//! Collision geometry of the job's world and penetration-depth queries for the robot.
//!
//! The thesis samples the bodies into point clouds and only flags collisions (4.3.2, "MRP
//! infeasibility"); following its Chapter 6 recommendation this module uses analytic shapes
//! (boxes for walls, obstacles and the platform, capsules for the arm links) and returns how
//! deep the robot intrudes, so that penalties can grade infeasible solutions. Narrow phase:
//! parry3d-f64 (separating axes for boxes and segments, GJK distances); no query allocates.

mod clearance;
mod closed_form;
mod hit;
mod primitives;
mod world;

pub use hit::{Clearance, Edge, Hit, Object, Penetration, RobotPart};
pub use world::{CollisionWorld, FloorBox, Walls};

#[cfg(test)]
mod tests;
