//! [`CollisionWorld`]: the walls and obstacles of one job, and the robot queries against them.

use super::hit::{Edge, Object, Penetration, RobotPart};
use super::primitives::{
    aabbs_overlap, box_aabb, box_box_depth_m, capsule_box_depth_m, capsule_floor_depth_m,
};
use crate::math::Pose;
use crate::robot::{RobotData, RobotModel};
use nalgebra::{Point3, Rotation3, Translation3, Vector3};

pub(super) type Aabb = (Point3<f64>, Point3<f64>);

/// The walls standing just outside the four edges of the rectangle
/// `[x_min, x_max] × [y_min, y_max]` [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walls {
    pub x_min_m: f64,
    pub x_max_m: f64,
    pub y_min_m: f64,
    pub y_max_m: f64,
    pub height_m: f64,
    pub thickness_m: f64,
}

/// A box standing on the floor: the pose of its centre and its half extents [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorBox {
    pub world_from_box: Pose,
    pub half_extents_m: Vector3<f64>,
}

/// One static box of the world.
#[derive(Debug, Clone)]
pub(super) struct StaticBox {
    pub(super) object: Object,
    world_from_box: Pose,
    pub(super) box_from_world: Pose,
    pub(super) half_m: Vector3<f64>,
    pub(super) aabb: Aabb,
}

impl StaticBox {
    fn new(object: Object, world_from_box: Pose, half_m: Vector3<f64>) -> Self {
        StaticBox {
            object,
            world_from_box,
            box_from_world: world_from_box.inverse(),
            half_m,
            aabb: box_aabb(&world_from_box, &half_m),
        }
    }
}

/// The static collision geometry of a job: four walls just outside the workspace edges and
/// the obstacles, all boxes standing on the floor; plus the floor plane itself. Immutable;
/// share it between workers.
///
/// Depths are true penetration depths (shortest separating translation), so a capsule that
/// pierces more than half-way through a wall reports the shorter way out through the wall's
/// back face.
#[derive(Debug, Clone)]
pub struct CollisionWorld {
    pub(super) boxes: Vec<StaticBox>,
}

impl CollisionWorld {
    /// Walls of the workspace's height and thickness, each long enough to overlap its
    /// neighbours at the corners, then one box per obstacle (`Object::Obstacle(i)`).
    pub fn new(walls: &Walls, obstacles: impl IntoIterator<Item = FloorBox>) -> Self {
        let (t, h) = (walls.thickness_m, walls.height_m);
        let cx = 0.5 * (walls.x_min_m + walls.x_max_m);
        let cy = 0.5 * (walls.y_min_m + walls.y_max_m);
        let depth_y = walls.y_max_m - walls.y_min_m;
        let width_x = walls.x_max_m - walls.x_min_m;
        let along_y = Vector3::new(0.5 * t, 0.5 * depth_y + t, 0.5 * h);
        let along_x = Vector3::new(0.5 * width_x + t, 0.5 * t, 0.5 * h);
        let wall = |edge, x: f64, y: f64, half| {
            StaticBox::new(
                Object::Wall(edge),
                Pose::from_parts(Translation3::new(x, y, 0.5 * h), Rotation3::identity()),
                half,
            )
        };
        let mut boxes = vec![
            wall(Edge::XMin, walls.x_min_m - 0.5 * t, cy, along_y),
            wall(Edge::XMax, walls.x_max_m + 0.5 * t, cy, along_y),
            wall(Edge::YMin, cx, walls.y_min_m - 0.5 * t, along_x),
            wall(Edge::YMax, cx, walls.y_max_m + 0.5 * t, along_x),
        ];
        boxes.extend(
            obstacles.into_iter().enumerate().map(|(i, o)| {
                StaticBox::new(Object::Obstacle(i), o.world_from_box, o.half_extents_m)
            }),
        );
        CollisionWorld { boxes }
    }

    /// The pose and half extents of every static box, walls first (for plots and debugging).
    pub fn boxes(&self) -> impl Iterator<Item = (Object, &Pose, &Vector3<f64>)> {
        self.boxes
            .iter()
            .map(|b| (b.object, &b.world_from_box, &b.half_m))
    }

    /// Deepest intrusion of the platform box (footprint × height, standing on the floor at
    /// `world_from_platform`) into a wall or obstacle.
    pub fn platform_penetration(
        &self,
        model: &RobotModel,
        world_from_platform: &Pose,
    ) -> Penetration {
        let (world_from_box, half) = platform_box(model, world_from_platform);
        let aabb = box_aabb(&world_from_box, &half);
        let mut result = Penetration::CLEAR;
        for b in &self.boxes {
            if aabbs_overlap(&aabb, &b.aabb) {
                let depth = box_box_depth_m(&(b.box_from_world * world_from_box), &b.half_m, &half);
                result.record(depth, RobotPart::Platform, b.object);
            }
        }
        result
    }

    /// Deepest intrusion of an arm link capsule into a wall, an obstacle, the floor or the
    /// robot's own platform box. Run [`crate::kinematics::forward_kinematics`] on `data`
    /// first: the capsules are placed with `data.world_from_frame[link.body]`, the platform
    /// with `data.world_from_platform`. Links on body 1 stand on the platform and are not
    /// tested against it. Poses must be finite.
    pub fn arm_penetration(&self, model: &RobotModel, data: &RobotData) -> Penetration {
        let (world_from_platform_box, platform_half) =
            platform_box(model, &data.world_from_platform);
        let platform_box_from_world = world_from_platform_box.inverse();
        let mut result = Penetration::CLEAR;
        for (k, link) in model.links.iter().enumerate() {
            let part = RobotPart::Link(k);
            let pose = &data.world_from_frame[link.body];
            let (a, b, r) = (
                pose * link.start_in_body,
                pose * link.end_in_body,
                link.radius_m,
            );
            result.record(capsule_floor_depth_m(&a, &b, r), part, Object::Floor);
            let grow = Vector3::repeat(r);
            let aabb = (a.inf(&b) - grow, a.sup(&b) + grow);
            for s in &self.boxes {
                if aabbs_overlap(&aabb, &s.aabb) {
                    let depth = capsule_box_depth_m(
                        &(s.box_from_world * a),
                        &(s.box_from_world * b),
                        r,
                        &s.half_m,
                    );
                    result.record(depth, part, s.object);
                }
            }
            if link.body != 1 {
                let depth = capsule_box_depth_m(
                    &(platform_box_from_world * a),
                    &(platform_box_from_world * b),
                    r,
                    &platform_half,
                );
                result.record(depth, part, Object::Platform);
            }
        }
        result
    }

    /// The deeper of [`Self::platform_penetration`] (at `data.world_from_platform`) and
    /// [`Self::arm_penetration`].
    pub fn robot_penetration(&self, model: &RobotModel, data: &RobotData) -> Penetration {
        self.platform_penetration(model, &data.world_from_platform)
            .max(self.arm_penetration(model, data))
    }
}

/// Centre pose and half extents of the platform box.
pub(super) fn platform_box(model: &RobotModel, world_from_platform: &Pose) -> (Pose, Vector3<f64>) {
    let p = &model.platform;
    let half = Vector3::new(p.half_x_m, p.half_y_m, 0.5 * p.height_m);
    (
        world_from_platform * Translation3::new(0.0, 0.0, half.z),
        half,
    )
}
