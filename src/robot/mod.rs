//! The robot: an immutable [`RobotModel`] (geometry, DH table, inertias, limits) built from a
//! serialisable [`RobotSpec`], and a [`RobotData`] scratch workspace for the algorithms.
//!
//! # The one DH convention
//! Standard (distal) Denavit–Hartenberg, (3.6)–(3.7) with NOTES 1:
//! `parent_from_child_i = Rz(q_i) · Tz(d_i) · Tx(a_i) · Rx(α_i)`. Joint `i` turns about
//! `z_{i−1}` through the origin of frame `i−1`; body `i` is rigidly attached to frame `i`.
//! Joint coordinates `q_i = θ_i + θ_off,i` (3.5); the rotation uses `q_i` itself and the joint
//! limits are limits on `q` (NOTES 2). Frame 0 is the manipulator base, with the orientation of
//! the platform frame; frame 6 is the tool tip.
//!
//! # Platform frame
//! Origin at the centre of the platform footprint at floor height, x along the 0.7 m side,
//! y along the 0.9 m side, z up; world pose `[x, y, θ]` (3.1)–(3.3).

mod data;
mod limits;
mod model;
mod registry;
mod spec;

pub use data::RobotData;
pub use limits::{MotionLimits, MotionLimitsSpec, check_limits_spec};
#[cfg(test)]
pub(crate) use limits::{realistic_jerk_limits, realistic_limits};
pub use model::{Body, DhJoint, LinkGeometry, ModelError, Platform, RobotModel};
pub use registry::{MODELS_KEPT, ModelRegistry};
pub use spec::{DhRowSpec, JointLimitSpec, LinkSpec, PlatformSpec, RobotSpec};

/// Number of arm joints.
pub const N_JOINTS: usize = 6;
/// Number of generalized coordinates: platform x, y, θ, then the six arm joints.
pub const N_DOF: usize = 9;
