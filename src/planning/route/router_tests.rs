//! Routes around boxes: driven around, clear at dense samples, a free move stays one move,
//! deterministic, and none through a closed-off room.

use super::super::pose_check::{PoseCheck, straight_move_is_clear};
use super::*;
use crate::collision::FloorBox;
use crate::math::Pose;
use crate::trajectory::QuarticPath;
use nalgebra::Translation3;
use std::f64::consts::FRAC_PI_2;

/// The thesis workspace x ∈ [−3, 3], y ∈ [−1, 5] with floor boxes `(x, y, half x, half y)`,
/// 0.4 m high.
fn room(boxes: &[[f64; 4]]) -> (Walls, CollisionWorld) {
    let walls = Walls {
        x_min_m: -3.0,
        x_max_m: 3.0,
        y_min_m: -1.0,
        y_max_m: 5.0,
        height_m: 0.5,
        thickness_m: 0.1,
    };
    let boxes = boxes.iter().map(|b| FloorBox {
        world_from_box: Pose::from_parts(
            Translation3::new(b[0], b[1], 0.2),
            nalgebra::Rotation3::identity(),
        ),
        half_extents_m: Vector3::new(b[2], b[3], 0.2),
    });
    let world = CollisionWorld::new(&walls, boxes);
    (walls, world)
}

/// Every route move, sampled densely as the quartic with p5 = 0 the planner drives, is
/// clear for the real footprint with the arm at rest.
fn assert_clear_at_dense_samples(model: &RobotModel, world: &CollisionWorld, r: &[Vector3<f64>]) {
    let mut check = PoseCheck::new(model, world);
    for w in r.windows(2) {
        let path = QuarticPath::new(w[0], w[1], Vector3::zeros());
        for k in 0..=400 {
            let pose = path.eval(k as f64 / 400.0).0;
            assert!(check.pose_is_clear(&pose, 0.0), "collides at {pose:?}");
        }
    }
}

#[test]
fn a_free_straight_move_stays_one_move() {
    let model = RobotModel::vincitech();
    let (walls, world) = room(&[]);
    let (from, to) = (
        Vector3::new(-1.5, 2.0, 0.0),
        Vector3::new(1.5, 2.5, FRAC_PI_2),
    );
    let route = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
    assert_eq!(route, vec![from, to]);
}

#[test]
fn a_box_in_the_way_is_driven_around_with_the_clearance() {
    let model = RobotModel::vincitech();
    let (walls, world) = room(&[[0.0, 2.0, 0.3, 0.3]]);
    let (from, to) = (Vector3::new(-1.8, 2.0, 0.0), Vector3::new(1.8, 2.0, 0.0));
    assert!(!straight_move_is_clear(&model, &world, &from, &to));
    let route = platform_route(&model, &world, &walls, &from, &to, 0.05).unwrap();
    assert!(route.len() >= 3, "{route:?}");
    assert_eq!((route[0], route[route.len() - 1]), (from, to));
    assert_clear_at_dense_samples(&model, &world, &route);
    // Away from the ends the footprint keeps the clearance.
    let mut check = PoseCheck::new(&model, &world);
    for w in &route[1..route.len() - 1] {
        assert!(check.pose_is_clear(w, 0.049), "{w:?}");
    }
    // The detour is short: around a 0.6 m box with a 0.9 m wide platform.
    let length: f64 = route
        .windows(2)
        .map(|w| (w[1].xy() - w[0].xy()).norm())
        .sum();
    assert!(length < 3.6 + 1.2, "route length {length} m");
}

#[test]
fn a_route_is_deterministic() {
    let model = RobotModel::vincitech();
    let (walls, world) = room(&[[0.0, 2.0, 0.3, 0.3], [0.8, 3.0, 0.1, 0.6]]);
    let (from, to) = (
        Vector3::new(-1.8, 2.0, 0.3),
        Vector3::new(1.8, 2.4, FRAC_PI_2),
    );
    let a = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
    let b = platform_route(&model, &world, &walls, &from, &to, 0.02).unwrap();
    assert_eq!(a, b);
    assert_clear_at_dense_samples(&model, &world, &a);
}

#[test]
fn a_closed_off_goal_has_no_route() {
    let model = RobotModel::vincitech();
    // A full-width barrier across the room at y = 2.
    let (walls, world) = room(&[[0.0, 2.0, 3.1, 0.05]]);
    let (from, to) = (Vector3::new(0.0, 0.5, 0.0), Vector3::new(0.0, 3.5, 0.0));
    assert_eq!(
        platform_route(&model, &world, &walls, &from, &to, 0.02),
        None
    );
}

#[test]
fn a_router_remembers_what_a_start_cannot_reach() {
    let model = RobotModel::vincitech();
    // A pen against the y_max wall, closed on three sides.
    let (walls, world) = room(&[
        [-0.8, 4.0, 0.05, 1.0],
        [1.0, 4.0, 0.05, 1.0],
        [0.1, 3.0, 0.95, 0.05],
    ]);
    let mut router = Router::new(&model, &world, &walls, 0.02);
    let from = Vector3::new(-2.0, 1.0, 0.0);
    assert_eq!(router.route(&from, &Vector3::new(0.1, 4.2, 0.0)), None);
    assert_eq!(router.route(&from, &Vector3::new(0.2, 4.3, 0.3)), None);
    let outside = Vector3::new(2.0, 1.5, 0.0);
    let route = router.route(&from, &outside).unwrap();
    assert_eq!(route[route.len() - 1], outside);
    assert_clear_at_dense_samples(&model, &world, &route);
}

#[test]
fn a_turn_in_place_is_held_to_the_clearance_between_its_ends() {
    // Turning a quarter turn at (0, 2), the footprint's rear right corner (0.570 m from the
    // centre) sweeps past −y at 38°, 1 cm short of a box standing 0.58–0.68 m from the
    // centre: clear by 13 cm at both ends, within the 2 cm clearance in between.
    let model = RobotModel::vincitech();
    let (walls, world) = room(&[[0.0, 2.0 - 0.63, 0.05, 0.05]]);
    let (from, to) = (
        Vector3::new(0.0, 2.0, 0.0),
        Vector3::new(0.0, 2.0, FRAC_PI_2),
    );
    let mut check = PoseCheck::new(&model, &world);
    assert!(check.pose_is_clear(&from, 0.1) && check.pose_is_clear(&to, 0.1));
    let (hx, hy) = (model.platform.half_x_m, model.platform.half_y_m);
    let mid = Vector3::new(0.0, 2.0, hx.atan2(hy));
    assert!(check.pose_is_clear(&mid, 0.0) && !check.pose_is_clear(&mid, 0.02));
    let mut router = Router::new(&model, &world, &walls, 0.02);
    assert!(!router.straight_keeps_clearance(&from, &to));
    let route = router.route(&from, &to).expect("a route around the box");
    assert!(route.len() > 2, "{route:?}");
    let mut inflated = PoseCheck::new(&model, &world);
    for w in route.windows(2) {
        for k in 0..=200 {
            let pose = w[0] + (w[1] - w[0]) * (k as f64 / 200.0);
            assert!(inflated.pose_is_clear(&pose, 0.0), "collides at {pose:?}");
        }
    }
}
