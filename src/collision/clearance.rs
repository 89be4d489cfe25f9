//! Clearance queries: the smallest signed distance between the robot and the world — walls,
//! obstacles, the floor and, for the arm, the robot's own platform — as a certified lower
//! bound, capped so that pairs far apart cost only a bounding-box test.

use super::hit::{Clearance, Object, RobotPart};
use super::primitives::{
    aabb_gap_m, box_aabb, box_box_distance_m, capsule_box_distance_m, capsule_floor_distance_m,
};
use super::world::{CollisionWorld, platform_box};
use crate::math::Pose;
use crate::robot::{RobotData, RobotModel};
use nalgebra::Vector3;

impl CollisionWorld {
    /// Clearance of the platform box (footprint × height, on the floor at
    /// `world_from_platform`) from the walls and obstacles; gaps of `cap_m` or more count as
    /// `cap_m`.
    pub fn platform_clearance(
        &self,
        model: &RobotModel,
        world_from_platform: &Pose,
        cap_m: f64,
    ) -> Clearance {
        let (world_from_box, half) = platform_box(model, world_from_platform);
        let aabb = box_aabb(&world_from_box, &half);
        let mut result = Clearance::beyond(cap_m);
        for b in &self.boxes {
            if aabb_gap_m(&aabb, &b.aabb) < result.distance_m {
                let box_from_platform = b.box_from_world * world_from_box;
                let d = box_box_distance_m(&box_from_platform, &b.half_m, &half, result.distance_m);
                result.record(d, RobotPart::Platform, b.object);
            }
        }
        result
    }

    /// Clearance of the arm link capsules from the walls, the obstacles, the floor and the
    /// platform box (links on body 1 stand on the platform and are not tested against it);
    /// gaps of `cap_m` or more count as `cap_m`. Run
    /// [`crate::kinematics::forward_kinematics`] on `data` first.
    pub fn arm_clearance(&self, model: &RobotModel, data: &RobotData, cap_m: f64) -> Clearance {
        let (world, own) = self.arm_clearances(model, data, cap_m);
        world.min(own)
    }

    /// [`Self::arm_clearance`] in two parts: from the walls, obstacles and floor, and from
    /// the robot's own platform (which a motion of the platform alone leaves unchanged).
    pub fn arm_clearances(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
    ) -> (Clearance, Clearance) {
        self.link_clearances(model, data, cap_m, true)
    }

    /// The first part of [`Self::arm_clearances`] alone: the arm from the walls, obstacles
    /// and floor (for a platform motion with the arm at rest, whose distance from its own
    /// platform is that of the rest pose).
    pub fn arm_world_clearance(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
    ) -> Clearance {
        self.link_clearances(model, data, cap_m, false).0
    }

    /// The platform with the arm from the walls, obstacles and floor: the first part of
    /// [`Self::robot_clearances`] alone.
    pub fn robot_world_clearance(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
    ) -> Clearance {
        let platform = self.platform_clearance(model, &data.world_from_platform, cap_m);
        platform.min(self.arm_world_clearance(model, data, cap_m))
    }

    /// The arm links from the world and, with `own`, from the platform (else the second
    /// part stays at `cap_m`).
    fn link_clearances(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
        own_platform: bool,
    ) -> (Clearance, Clearance) {
        let (world_from_platform_box, platform_half) =
            platform_box(model, &data.world_from_platform);
        let platform_box_from_world = world_from_platform_box.inverse();
        let mut result = Clearance::beyond(cap_m);
        let mut own = Clearance::beyond(cap_m);
        for (k, link) in model.links.iter().enumerate() {
            let part = RobotPart::Link(k);
            let pose = &data.world_from_frame[link.body];
            let (a, b, r) = (
                pose * link.start_in_body,
                pose * link.end_in_body,
                link.radius_m,
            );
            result.record(capsule_floor_distance_m(&a, &b, r), part, Object::Floor);
            let grow = Vector3::repeat(r);
            let aabb = (a.inf(&b) - grow, a.sup(&b) + grow);
            for s in &self.boxes {
                if aabb_gap_m(&aabb, &s.aabb) < result.distance_m {
                    let d = capsule_box_distance_m(
                        &(s.box_from_world * a),
                        &(s.box_from_world * b),
                        r,
                        &s.half_m,
                        result.distance_m,
                    );
                    result.record(d, part, s.object);
                }
            }
            if own_platform && link.body != 1 {
                let d = capsule_box_distance_m(
                    &(platform_box_from_world * a),
                    &(platform_box_from_world * b),
                    r,
                    &platform_half,
                    own.distance_m,
                );
                own.record(d, part, Object::Platform);
            }
        }
        (result, own)
    }

    /// The nearer of [`Self::platform_clearance`] (at `data.world_from_platform`) and
    /// [`Self::arm_clearance`].
    pub fn robot_clearance(&self, model: &RobotModel, data: &RobotData, cap_m: f64) -> Clearance {
        let (world, own) = self.robot_clearances(model, data, cap_m);
        world.min(own)
    }

    /// [`Self::robot_clearance`] in two parts: the platform and the arm from the walls,
    /// obstacles and floor; the arm from its own platform.
    pub fn robot_clearances(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
    ) -> (Clearance, Clearance) {
        let platform = self.platform_clearance(model, &data.world_from_platform, cap_m);
        let (arm, own) = self.arm_clearances(model, data, cap_m);
        (platform.min(arm), own)
    }
}
