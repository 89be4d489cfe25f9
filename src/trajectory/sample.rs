//! One sample of a trajectory, and per-segment summaries.

use crate::dynamics::Energy;
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// The state of the whole robot at one instant, with the power it draws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time from the start of the plan [s].
    pub t_s: f64,
    /// Platform pose `[x m, y m, θ rad]` in the world, its rate and acceleration.
    pub platform: Vector3<f64>,
    pub platform_velocity: Vector3<f64>,
    pub platform_acceleration: Vector3<f64>,
    /// Joint coordinates [rad], rates [rad/s], accelerations [rad/s²].
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    pub qdd: Vector6<f64>,
    /// Tool tip in the world [m] and its orientation as ZYZ Euler angles [rad].
    pub tool_position_m: Vector3<f64>,
    pub tool_zyz_rad: Vector3<f64>,
    /// Power drawn by the arm (4.41) and the platform (4.35)+(4.37) [W].
    pub power_arm_w: f64,
    pub power_platform_w: f64,
    /// Index of the segment this sample belongs to.
    pub segment: usize,
}

/// A segment of the plan: which task, which of the five kinds, when, and its energy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct SegmentSummary {
    /// Index of the task (0-based) the segment serves.
    pub task: usize,
    pub kind: super::kind::SegmentKind,
    /// Time from the start of the plan at which the segment starts [s].
    pub start_s: f64,
    /// Duration of the segment [s].
    pub duration_s: f64,
    /// Energy drawn during the segment [J].
    pub energy: Energy,
    /// Physical lower bound on the energy of any motion between the same end states in the
    /// same time [J]: `m_total d²/T²` for a platform move, the potential-energy gain for an
    /// arm move — how much any optimizer could still gain.
    pub lower_bound_j: f64,
    /// Certified lower bound of the robot–world distance over the segment, between its
    /// samples too [m]; absent in plans stored before the certificate existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "service", schema(value_type = f64))]
    pub min_clearance_m: Option<f64>,
    /// Indices `[first, last]` of its samples in the trajectory.
    #[cfg_attr(feature = "service", schema(min_items = 2, max_items = 2))]
    pub samples: [usize; 2],
}
