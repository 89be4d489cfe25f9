//! Kinematics of the mobile manipulator: forward kinematics of every frame (3.6)–(3.9),
//! the geometric and analytical Jacobians (3.10)–(3.19), the closed-form inverse kinematics
//! (3.20)–(3.30) and the singularity measure.

mod fk;
mod ik;
mod jacobian;

pub use fk::{
    carry_link_ends, forward_kinematics, forward_kinematics_base, forward_kinematics_from_joints,
    place_frames_in_world, place_link_ends, place_link_ends_on_platform, world_frames_from_joints,
    world_from_base,
};
pub use ik::{
    IkBranch, IkError, IkSolution, IkSolutions, inverse_kinematics, inverse_kinematics_on_branch,
    inverse_kinematics_world,
};
pub use jacobian::{
    AnalyticJacobianError, analytic_jacobian, compute_jacobian, jacobian_derivative_times_rates,
    min_singular_value, zyz_rate_matrix,
};
