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
use nalgebra::{Point3, Vector3};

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

    /// [`Self::arm_clearances`] of the link end points `ends` (one pair per link of
    /// `model.links`, in the world) with the platform at `world_from_platform`: for a caller
    /// that has placed the points already ([`crate::kinematics::place_link_ends`]).
    pub fn arm_clearances_of_link_ends(
        &self,
        model: &RobotModel,
        ends: &[[Point3<f64>; 2]],
        world_from_platform: &Pose,
        cap_m: f64,
    ) -> (Clearance, Clearance) {
        self.link_clearances_with(model, world_from_platform, cap_m, true, |k| {
            (ends[k][0], ends[k][1])
        })
    }

    /// [`Self::robot_world_clearance`] of the link end points `ends` (in the world) with the
    /// platform at `world_from_platform`.
    pub fn robot_world_clearance_of_link_ends(
        &self,
        model: &RobotModel,
        ends: &[[Point3<f64>; 2]],
        world_from_platform: &Pose,
        cap_m: f64,
    ) -> Clearance {
        let platform = self.platform_clearance(model, world_from_platform, cap_m);
        let (arm, _) = self.link_clearances_with(model, world_from_platform, cap_m, false, |k| {
            (ends[k][0], ends[k][1])
        });
        platform.min(arm)
    }

    /// The arm links from the world and, with `own`, from the platform (else the second
    /// part stays at `cap_m`), the links' end points from their bodies' world poses.
    fn link_clearances(
        &self,
        model: &RobotModel,
        data: &RobotData,
        cap_m: f64,
        own_platform: bool,
    ) -> (Clearance, Clearance) {
        self.link_clearances_with(model, &data.world_from_platform, cap_m, own_platform, |k| {
            let link = &model.links[k];
            let pose = &data.world_from_frame[link.body];
            (pose * link.start_in_body, pose * link.end_in_body)
        })
    }

    /// The core of the link queries: link `k`'s capsule axis runs between the points
    /// `ends(k)` in the world.
    fn link_clearances_with(
        &self,
        model: &RobotModel,
        world_from_platform: &Pose,
        cap_m: f64,
        own_platform: bool,
        ends: impl Fn(usize) -> (Point3<f64>, Point3<f64>),
    ) -> (Clearance, Clearance) {
        let (world_from_platform_box, platform_half) = platform_box(model, world_from_platform);
        let platform_box_from_world = world_from_platform_box.inverse();
        let mut result = Clearance::beyond(cap_m);
        let mut own = Clearance::beyond(cap_m);
        for (k, link) in model.links.iter().enumerate() {
            let part = RobotPart::Link(k);
            let (a, b) = ends(k);
            let r = link.radius_m;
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
