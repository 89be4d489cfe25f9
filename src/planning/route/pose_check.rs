//! Whether the platform with the arm at rest is clear of walls and obstacles, at one pose or
//! along a straight platform move, by at least a given clearance.

use crate::collision::CollisionWorld;
use crate::kinematics::forward_kinematics;
use crate::robot::{RobotData, RobotModel};
use nalgebra::Vector3;

/// Largest distance between the poses checked along a straight move [m of centre path or of
/// wheel arc].
pub const CHECK_STEP_M: f64 = 0.01;

/// Checks platform poses (arm at rest) against a world: the distance of the platform and
/// the resting arm from the walls and obstacles against a required clearance.
pub struct PoseCheck<'a> {
    model: &'a RobotModel,
    world: &'a CollisionWorld,
    data: RobotData,
}

impl<'a> PoseCheck<'a> {
    pub fn new(model: &'a RobotModel, world: &'a CollisionWorld) -> Self {
        PoseCheck {
            model,
            world,
            data: model.create_data(),
        }
    }

    /// The robot whose poses are checked.
    pub fn model(&self) -> &'a RobotModel {
        self.model
    }

    /// The platform at `pose` and the arm at rest are at least `inflation_m` from the walls
    /// and obstacles (the arm's distance from its own platform does not change with the
    /// pose and is not part of it; touching counts as clear at 0).
    pub fn pose_is_clear(&mut self, pose: &Vector3<f64>, inflation_m: f64) -> bool {
        forward_kinematics(self.model, &mut self.data, pose, &self.model.q_rest);
        let (world, _) = self
            .world
            .robot_clearances(self.model, &self.data, inflation_m + 1e-3);
        world.distance_m >= inflation_m
    }

    /// The straight platform move `from → to` (x, y and θ interpolated together, the path of
    /// a quartic with p5 = 0) is clear at poses at most [`CHECK_STEP_M`] apart, with the
    /// inflation `inflation(pose)` at each.
    pub fn move_is_clear(
        &mut self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        inflation: impl Fn(&Vector3<f64>) -> f64,
    ) -> bool {
        let n = self.pieces(from, to, CHECK_STEP_M);
        (0..=n).all(|k| {
            let pose = from + (to - from) * (k as f64 / n as f64);
            self.pose_is_clear(&pose, inflation(&pose))
        })
    }

    /// The poses strictly between the ends of the straight move `from → to`, at most `step_m`
    /// apart, are clear with the inflation `inflation(pose)` at each.
    pub fn between_is_clear(
        &mut self,
        from: &Vector3<f64>,
        to: &Vector3<f64>,
        step_m: f64,
        inflation: impl Fn(&Vector3<f64>) -> f64,
    ) -> bool {
        let n = self.pieces(from, to, step_m);
        (1..n).all(|k| {
            let pose = from + (to - from) * (k as f64 / n as f64);
            self.pose_is_clear(&pose, inflation(&pose))
        })
    }

    /// Pieces of at most `step_m` (centre path or wheel arc) a straight move splits into.
    fn pieces(&self, from: &Vector3<f64>, to: &Vector3<f64>, step_m: f64) -> usize {
        (move_length_m(self.model, from, to) / step_m)
            .ceil()
            .max(1.0) as usize
    }
}

/// Half diagonal of the footprint: the wheel's lever arm when the platform turns.
pub fn turn_radius_m(model: &RobotModel) -> f64 {
    model.platform.half_x_m.hypot(model.platform.half_y_m)
}

/// The larger of the centre path and the wheel arc of a straight move (4.30).
pub fn move_length_m(model: &RobotModel, from: &Vector3<f64>, to: &Vector3<f64>) -> f64 {
    (to.xy() - from.xy())
        .norm()
        .max(turn_radius_m(model) * (to.z - from.z).abs())
}

/// The straight move `from → to` is clear for the real footprint and the arm at rest.
pub fn straight_move_is_clear(
    model: &RobotModel,
    world: &CollisionWorld,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> bool {
    PoseCheck::new(model, world).move_is_clear(from, to, |_| 0.0)
}
