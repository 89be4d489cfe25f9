//! Forward kinematics (3.4), (3.6)–(3.9).

use crate::math::{Pose, world_from_platform};
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use nalgebra::{Translation3, Vector3, Vector6};

/// Fill `data.parent_from_child` and `data.base_from_frame` (frames 0..6 in frame 0) (3.8).
/// q: joint coordinates [rad], len 6.
#[inline]
pub fn forward_kinematics_base(model: &RobotModel, data: &mut RobotData, q: &Vector6<f64>) {
    data.base_from_frame[0] = Pose::identity();
    for i in 0..N_JOINTS {
        data.parent_from_child[i] = model.dh[i].parent_from_child(q[i]);
        data.base_from_frame[i + 1] = data.base_from_frame[i] * data.parent_from_child[i];
    }
}

/// The pose of frame 0 (arm base) in the world: (3.4) with `R_m^mrp = I`.
/// platform: `[x m, y m, θ rad]`.
pub fn world_from_base(model: &RobotModel, platform: &Vector3<f64>) -> Pose {
    world_from_platform(platform) * Translation3::from(model.platform.arm_base_in_platform)
}

/// Forward kinematics of every frame, in frame 0 and in the world (3.6)–(3.9).
/// platform: `[x m, y m, θ rad]`; q: joint coordinates [rad], len 6.
pub fn forward_kinematics(
    model: &RobotModel,
    data: &mut RobotData,
    platform: &Vector3<f64>,
    q: &Vector6<f64>,
) {
    for i in 0..N_JOINTS {
        data.parent_from_child[i] = model.dh[i].parent_from_child(q[i]);
    }
    forward_kinematics_from_joints(model, data, platform);
}

/// [`forward_kinematics`] from the joint transforms already in `data.parent_from_child` —
/// those the Newton–Euler pass has just computed for the same joint coordinates — without
/// evaluating them again: the products (3.8) and the world poses (3.6)–(3.9).
/// platform: `[x m, y m, θ rad]`.
pub fn forward_kinematics_from_joints(
    model: &RobotModel,
    data: &mut RobotData,
    platform: &Vector3<f64>,
) {
    data.base_from_frame[0] = Pose::identity();
    for i in 0..N_JOINTS {
        data.base_from_frame[i + 1] = data.base_from_frame[i] * data.parent_from_child[i];
    }
    place_frames_in_world(model, data, platform);
}

/// The world poses (3.6)–(3.9) alone, `data.world_from_platform` and `data.world_from_frame`,
/// from the joint transforms already in `data.parent_from_child` (those of the Newton–Euler
/// pass): each frame from its parent in the world, without the poses in frame 0
/// (`data.base_from_frame` is left as it was). For the collision checks of a sample.
pub fn world_frames_from_joints(model: &RobotModel, data: &mut RobotData, platform: &Vector3<f64>) {
    data.world_from_platform = world_from_platform(platform);
    data.world_from_frame[0] =
        data.world_from_platform * Translation3::from(model.platform.arm_base_in_platform);
    for i in 0..N_JOINTS {
        data.world_from_frame[i + 1] = data.world_from_frame[i] * data.parent_from_child[i];
    }
}

/// The end points of every link capsule's axis in the world, `data.link_ends_in_world`, from
/// the world poses `data.world_from_frame` of the links' bodies.
pub fn place_link_ends(model: &RobotModel, data: &mut RobotData) {
    for (ends, link) in data.link_ends_in_world.iter_mut().zip(&model.links) {
        let pose = &data.world_from_frame[link.body];
        *ends = [pose * link.start_in_body, pose * link.end_in_body];
    }
}

/// The end points of every link capsule's axis in the platform frame with the arm at `q`
/// [rad], `data.link_ends_in_platform` (and the frames of `q` in frame 0).
pub fn place_link_ends_on_platform(model: &RobotModel, data: &mut RobotData, q: &Vector6<f64>) {
    forward_kinematics_base(model, data, q);
    let platform_from_base = Translation3::from(model.platform.arm_base_in_platform);
    for (ends, link) in data.link_ends_in_platform.iter_mut().zip(&model.links) {
        let pose = platform_from_base * data.base_from_frame[link.body];
        *ends = [pose * link.start_in_body, pose * link.end_in_body];
    }
}

/// The link end points in the world, `data.link_ends_in_world`, of the arm at rest on the
/// platform ([`place_link_ends_on_platform`]) with the platform at `[x m, y m, θ rad]`; sets
/// `data.world_from_platform`. A rigid motion of the points alone: the frames are not moved.
pub fn carry_link_ends(data: &mut RobotData, platform: &Vector3<f64>) {
    data.world_from_platform = world_from_platform(platform);
    let pose = data.world_from_platform;
    for (world, on_platform) in data
        .link_ends_in_world
        .iter_mut()
        .zip(&data.link_ends_in_platform)
    {
        *world = [pose * on_platform[0], pose * on_platform[1]];
    }
}

/// The world poses (3.6)–(3.9) of the frames `data.base_from_frame` already holds, with the
/// platform at `[x m, y m, θ rad]`: what moving the platform alone changes.
pub fn place_frames_in_world(model: &RobotModel, data: &mut RobotData, platform: &Vector3<f64>) {
    data.world_from_platform = world_from_platform(platform);
    let world_from_base =
        data.world_from_platform * Translation3::from(model.platform.arm_base_in_platform);
    for i in 0..=N_JOINTS {
        data.world_from_frame[i] = world_from_base * data.base_from_frame[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn the_upright_pose_puts_the_tip_at_0_0_0_8_in_frame_0() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let q = Vector6::new(0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0);
        forward_kinematics_base(&model, &mut data, &q);
        assert_relative_eq!(
            data.base_from_frame[6].translation.vector,
            Vector3::new(0.0, 0.0, 0.8),
            epsilon = 1e-12
        );
        // The tool axis points straight up.
        assert_relative_eq!(
            data.base_from_frame[6].rotation * Vector3::z(),
            Vector3::z(),
            epsilon = 1e-12
        );
        // Joint 2 sits at L_m,1 and the wrist centre at L_m,1 + L_m,2 + L_m,3.
        assert_relative_eq!(
            data.base_from_frame[1].translation.vector.z,
            0.1,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            data.base_from_frame[4].translation.vector.z,
            0.6,
            epsilon = 1e-12
        );
    }

    #[test]
    fn the_rest_pose_is_tucked_with_the_tool_pointing_down() {
        // NOTES 3: tool down, tip about 0.12 m above the platform top.
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        forward_kinematics_base(&model, &mut data, &model.q_rest);
        let tip = data.base_from_frame[6].translation.vector;
        let tool_z = data.base_from_frame[6].rotation * Vector3::z();
        assert_relative_eq!(tool_z, -Vector3::z(), epsilon = 1e-12);
        // Hand computation: joint 1 at 90° turns the arm plane onto frame-0 y. Link 2 leans
        // back 30° from vertical (q2 = −120°), link 3 is horizontal pointing forward
        // (q2 + q3 = 90°), the tool hangs 0.2 m straight down from the wrist.
        let (s30, c30) = (PI / 6.0).sin_cos();
        let r = -0.25 * s30 + 0.25;
        let h = 0.1 + 0.25 * c30 - 0.2;
        assert_relative_eq!(tip, Vector3::new(0.0, r, h), epsilon = 1e-12);
        assert!((h - 0.12).abs() < 0.01, "tip {h} m above the platform top");
    }

    #[test]
    fn world_frames_follow_the_platform_pose() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let platform = Vector3::new(1.0, 2.0, FRAC_PI_2);
        forward_kinematics(&model, &mut data, &platform, &model.q_rest);
        // Frame 0: centre + Rz(90°)·(0.315, 0.405, 0.3) = (1 − 0.405, 2 + 0.315, 0.3).
        assert_relative_eq!(
            data.world_from_frame[0].translation.vector,
            Vector3::new(1.0 - 0.405, 2.0 + 0.315, 0.3),
            epsilon = 1e-12
        );
        let expected = world_from_base(&model, &platform) * data.base_from_frame[6];
        assert_relative_eq!(
            data.world_from_frame[6].to_homogeneous(),
            expected.to_homogeneous(),
            epsilon = 1e-12
        );
    }
}
