//! [`RobotData`]: the scratch workspace the algorithms fill. Allocate once per worker with
//! [`RobotModel::create_data`]; no algorithm allocates after that.

use super::{N_DOF, N_JOINTS, RobotModel};
use crate::math::Pose;
use nalgebra::{Matrix6, Point3, SVector, Vector3};

/// Scratch buffers and results of the kinematics and dynamics algorithms.
#[derive(Debug, Clone)]
pub struct RobotData {
    /// `parent_from_child[i]`: frame i+1 in frame i (DH transform of joint i+1).
    pub parent_from_child: [Pose; N_JOINTS],
    /// `base_from_frame[i]`: frame i in frame 0 (frame 0 is the identity).
    pub base_from_frame: [Pose; N_JOINTS + 1],
    /// The platform frame (floor centre) in the world.
    pub world_from_platform: Pose,
    /// `world_from_frame[i]`: frame i in the world.
    pub world_from_frame: [Pose; N_JOINTS + 1],
    /// Geometric Jacobian of frame 6 w.r.t. q in frame-0 axes, linear rows first (3.10)–(3.14).
    pub jacobian: Matrix6<f64>,
    /// RNEA: angular velocity of body i+1 in its own frame [rad/s].
    pub omega: [Vector3<f64>; N_JOINTS],
    /// RNEA: angular acceleration of body i+1 in its own frame [rad/s²].
    pub alpha: [Vector3<f64>; N_JOINTS],
    /// RNEA: linear acceleration (gravity included) of origin i+1 in frame i+1 [m/s²].
    pub acc: [Vector3<f64>; N_JOINTS],
    /// RNEA: force exerted by body i on body i+1, in frame i+1 [N].
    pub force: [Vector3<f64>; N_JOINTS],
    /// RNEA: moment exerted by body i on body i+1 about origin i, in frame i+1 [N·m].
    pub moment: [Vector3<f64>; N_JOINTS],
    /// Generalized forces `[F_x, F_y, τ_z, τ_1..τ_6]`: platform forces along world x and y [N],
    /// torque about the vertical axis through the platform centre [N·m], joint torques [N·m].
    pub generalized_forces: SVector<f64, N_DOF>,
    /// Total force the floor must exert on the platform (weight support included), in platform
    /// axes [N].
    pub ground_force_in_platform: Vector3<f64>,
    /// Total moment the floor must exert on the platform about its floor centre, platform axes.
    pub ground_moment_in_platform: Vector3<f64>,
    /// The end points of each link capsule's axis (`model.links`, in order) in the world [m],
    /// as the kinematics' `place_link_ends` and `carry_link_ends` leave them.
    pub link_ends_in_world: Vec<[Point3<f64>; 2]>,
    /// The same in the platform frame, for motions of the platform that carry the arm at rest
    /// (`place_link_ends_on_platform`).
    pub link_ends_in_platform: Vec<[Point3<f64>; 2]>,
}

impl RobotModel {
    /// A scratch workspace sized for this model.
    pub fn create_data(&self) -> RobotData {
        RobotData::new(self)
    }
}

impl RobotData {
    /// Buffers for `model` (the arm is fixed at six joints; the link buffers hold one entry
    /// per link of the model).
    pub fn new(model: &RobotModel) -> Self {
        let z = Vector3::zeros();
        let ends = vec![[Point3::origin(); 2]; model.links.len()];
        RobotData {
            parent_from_child: [Pose::identity(); N_JOINTS],
            base_from_frame: [Pose::identity(); N_JOINTS + 1],
            world_from_platform: Pose::identity(),
            world_from_frame: [Pose::identity(); N_JOINTS + 1],
            jacobian: Matrix6::zeros(),
            omega: [z; N_JOINTS],
            alpha: [z; N_JOINTS],
            acc: [z; N_JOINTS],
            force: [z; N_JOINTS],
            moment: [z; N_JOINTS],
            generalized_forces: SVector::zeros(),
            ground_force_in_platform: z,
            ground_moment_in_platform: z,
            link_ends_in_world: ends.clone(),
            link_ends_in_platform: ends,
        }
    }
}
