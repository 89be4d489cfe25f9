//! Known-depth tests of the collision queries and property tests of the primitives against
//! an independent computation (support functions minimised over the sphere of directions).

use super::primitives::{
    box_box_depth_m, box_box_distance_m, capsule_box_depth_m, capsule_box_distance_m,
};
use super::*;
use crate::kinematics::forward_kinematics;
use crate::math::{Pose, world_from_platform};
use crate::robot::RobotModel;
use approx::assert_relative_eq;
use nalgebra::{Point3, Translation3, Vector3, Vector6};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// Thesis workspace x ∈ [−3, 3], y ∈ [−1, 5], 0.5 m walls, with the given obstacles
/// (`[x, y, yaw]`, 0.1 × 0.1 × 0.2 m, or the size given).
fn world(obstacles: &[([f64; 3], [f64; 3])]) -> (Walls, Vec<FloorBox>) {
    let walls = Walls {
        x_min_m: -3.0,
        x_max_m: 3.0,
        y_min_m: -1.0,
        y_max_m: 5.0,
        height_m: 0.5,
        thickness_m: 0.1,
    };
    let boxes = obstacles
        .iter()
        .map(|(p, s)| FloorBox {
            world_from_box: Pose::from_parts(
                Translation3::new(p[0], p[1], 0.5 * s[2]),
                crate::math::rot_z(p[2]),
            ),
            half_extents_m: 0.5 * Vector3::from(*s),
        })
        .collect();
    (walls, boxes)
}

fn collision_world(walls: &Walls, boxes: &[FloorBox]) -> CollisionWorld {
    CollisionWorld::new(walls, boxes.iter().copied())
}

const SMALL: [f64; 3] = [0.1, 0.1, 0.2];

fn platform(x: f64, y: f64, theta: f64) -> Pose {
    world_from_platform(&Vector3::new(x, y, theta))
}

#[test]
fn the_rest_pose_on_an_empty_workspace_is_clear() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    for start in [
        Vector3::new(-2.25, 3.0, FRAC_PI_2),
        Vector3::new(0.0, 2.0, 0.3),
        Vector3::new(-0.5, 3.0, FRAC_PI_2),
    ] {
        forward_kinematics(&model, &mut data, &start, &model.q_rest);
        assert_eq!(cw.arm_penetration(&model, &data), Penetration::CLEAR);
        assert_eq!(cw.robot_penetration(&model, &data), Penetration::CLEAR);
        assert!(
            cw.platform_penetration(&model, &data.world_from_platform)
                .is_clear()
        );
    }
}

#[test]
fn the_walls_close_the_corners_and_stand_just_outside_the_edges() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let walls: Vec<_> = cw.boxes().collect();
    assert_eq!(walls.len(), 4);
    let (object, pose, half) = walls[3];
    assert_eq!(object, Object::Wall(Edge::YMax));
    assert_relative_eq!(pose.translation.vector, Vector3::new(0.0, 5.05, 0.25));
    assert_relative_eq!(*half, Vector3::new(3.1, 0.05, 0.25));
    // The side walls run 0.1 m past both ends, so the corner square (3..3.1, 5..5.1) is
    // covered by both the x_max and the y_max wall.
    let (object, pose, half) = walls[1];
    assert_eq!(object, Object::Wall(Edge::XMax));
    assert_relative_eq!(pose.translation.vector, Vector3::new(3.05, 2.0, 0.25));
    assert_relative_eq!(*half, Vector3::new(0.05, 3.1, 0.25));
}

#[test]
fn an_arm_capsule_sunk_two_centimetres_into_a_wall_reports_that_depth() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    // Arm stretched horizontally along frame-0 +y at shoulder height: tip at (0, 0.7, 0.1) in
    // frame 0, tool along +y. With θ = 0 the tip is at world y = y_p + 0.405 + 0.7, the tool
    // capsule ends 0.025 m further: y_p + 1.13. Put that 0.02 m into the wall at y = 5.
    let q = Vector6::new(FRAC_PI_2, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0);
    forward_kinematics(&model, &mut data, &Vector3::new(0.0, 3.89, 0.0), &q);
    assert_relative_eq!(data.world_from_frame[6].translation.z, 0.4, epsilon = 1e-12);
    assert_relative_eq!(
        data.world_from_frame[6].translation.y,
        4.995,
        epsilon = 1e-12
    );
    let p = cw.arm_penetration(&model, &data);
    assert_relative_eq!(p.depth_m, 0.02, epsilon = 1e-12);
    let hit = p.hit.unwrap();
    assert_eq!(hit.object, Object::Wall(Edge::YMax));
    assert_eq!(hit.part, RobotPart::Link(3));
    assert_eq!(hit.describe(&model), "link4 in wall y_max");
    assert!(
        cw.platform_penetration(&model, &data.world_from_platform)
            .is_clear()
    );
    // Raised above the wall the same reach is clear.
    let q_up = Vector6::new(FRAC_PI_2, -0.6, 0.6 + FRAC_PI_2, 0.0, 0.0, 0.0);
    forward_kinematics(&model, &mut data, &Vector3::new(0.0, 3.89, 0.0), &q_up);
    assert!(cw.arm_penetration(&model, &data).is_clear());
}

#[test]
fn a_tool_below_the_floor_reports_the_floor() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    // Links 2 and 3 tilted down by φ (sin φ = 0.39) beyond the platform edge, tool vertical:
    // wrist at 0.4 − 0.5·0.39 = 0.205 m, tip 0.2 m lower, capsule bottom 0.02 m below z = 0.
    let phi = 0.39f64.asin();
    let q = Vector6::new(FRAC_PI_2, phi, FRAC_PI_2, 0.0, FRAC_PI_2 - phi, 0.0);
    forward_kinematics(&model, &mut data, &Vector3::new(0.0, 2.0, 0.0), &q);
    assert_relative_eq!(
        data.world_from_frame[6].translation.z,
        0.005,
        epsilon = 1e-12
    );
    let p = cw.arm_penetration(&model, &data);
    assert_relative_eq!(p.depth_m, 0.02, epsilon = 1e-12);
    assert_eq!(
        p.hit,
        Some(Hit {
            part: RobotPart::Link(3),
            object: Object::Floor
        })
    );
}

#[test]
fn a_tool_pushed_into_the_own_platform_reports_the_platform() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    // Arm horizontal back over the platform (frame-0 −y), tool pointing down: the tool
    // segment runs from 0.1 m above to 0.1 m below the platform top at platform x = 0.315,
    // 0.035 m from the +x side face. Shortest way out: sideways, 0.035 + 0.025 = 0.06 m.
    let q = Vector6::new(-FRAC_PI_2, 0.0, FRAC_PI_2, 0.0, FRAC_PI_2, 0.0);
    forward_kinematics(&model, &mut data, &Vector3::new(0.0, 2.0, 0.0), &q);
    let p = cw.arm_penetration(&model, &data);
    assert_relative_eq!(p.depth_m, 0.06, epsilon = 1e-12);
    assert_eq!(
        p.hit,
        Some(Hit {
            part: RobotPart::Link(3),
            object: Object::Platform
        })
    );
}

#[test]
fn the_platform_overlapping_an_obstacle_reports_the_overlap() {
    // Platform at the origin, θ = 0: x ∈ [−0.35, 0.35]. Obstacle 0.1 wide centred at
    // x = 0.37: 0.03 m overlap along x, everything else overlaps more.
    let (ws, obs) = world(&[([2.0, 3.0, 0.0], SMALL), ([0.37, 0.1, 0.0], SMALL)]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let p = cw.platform_penetration(&model, &platform(0.0, 0.0, 0.0));
    assert_relative_eq!(p.depth_m, 0.03, epsilon = 1e-12);
    assert_eq!(
        p.hit,
        Some(Hit {
            part: RobotPart::Platform,
            object: Object::Obstacle(1)
        })
    );
    let shifted = platform(0.0, 0.0, 0.0) * Translation3::new(-0.031, 0.0, 0.0);
    assert!(cw.platform_penetration(&model, &shifted).is_clear());
}

#[test]
fn a_rotated_platform_corner_in_an_obstacle_face_reports_the_corner_depth() {
    // θ = 30°: the footprint reaches x = 0.35 cos 30° + 0.45 sin 30° = 0.5281 m. A 1 m box
    // whose face is 0.01 m short of that takes the corner 0.01 m deep.
    let reach = 0.35 * 3f64.sqrt() / 2.0 + 0.45 * 0.5;
    let face = reach - 0.01;
    let (ws, obs) = world(&[([face + 0.5, 0.0, 0.0], [1.0, 1.0, 0.2])]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let p = cw.platform_penetration(&model, &platform(0.0, 0.0, std::f64::consts::FRAC_PI_6));
    assert_relative_eq!(p.depth_m, 0.01, epsilon = 1e-12);
    assert_eq!(p.hit.unwrap().object, Object::Obstacle(0));
}

#[test]
fn the_platform_against_a_wall_reports_the_wall_and_the_deeper_of_two() {
    let (ws, obs) = world(&[([2.3, 0.0, 0.0], SMALL)]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    // x_max = 3: platform to x = 3.04 (0.04 m into the wall), its −x side at 2.34 overlaps the
    // obstacle (x ≤ 2.35) by 0.01 m only.
    let p = cw.platform_penetration(&model, &platform(2.69, 0.0, 0.0));
    assert_relative_eq!(p.depth_m, 0.04, epsilon = 1e-12);
    assert_eq!(p.hit.unwrap().object, Object::Wall(Edge::XMax));
    assert!(
        cw.platform_penetration(&model, &platform(2.5, 2.0, 0.0))
            .is_clear()
    );
}

#[test]
fn a_yawed_obstacle_is_placed_with_its_yaw() {
    // 0.4 × 0.04 box turned 90° now extends along y: a capsule 0.15 m beside its centre in y
    // is inside it, one 0.15 m beside it in x is clear.
    let (ws, obs) = world(&[([1.0, 2.0, FRAC_PI_2], [0.4, 0.04, 0.2])]);
    let cw = collision_world(&ws, &obs);
    let (_, pose, half) = cw.boxes().nth(4).unwrap();
    let local = |p: Point3<f64>| pose.inverse_transform_point(&p);
    let inside = capsule_box_depth_m(
        &local(Point3::new(1.0, 2.15, 0.1)),
        &local(Point3::new(1.0, 2.15, 0.1)),
        0.01,
        half,
    );
    assert_relative_eq!(inside, 0.02 + 0.01, epsilon = 1e-12);
    let outside = capsule_box_depth_m(
        &local(Point3::new(1.15, 2.0, 0.1)),
        &local(Point3::new(1.15, 2.0, 0.1)),
        0.01,
        half,
    );
    assert_eq!(outside, 0.0);
}

#[test]
fn capsule_depths_of_hand_cases() {
    let h = Vector3::new(0.5, 0.5, 0.5);
    // Lying 0.02 m into the top face.
    let d = capsule_box_depth_m(
        &Point3::new(-2.0, 0.0, 0.53),
        &Point3::new(2.0, 0.0, 0.53),
        0.05,
        &h,
    );
    assert_relative_eq!(d, 0.02, epsilon = 1e-12);
    // Diagonal past an edge: distance from the edge (0.5, ·, 0.5) to the line through
    // (0.6, ·, 0.6) is 0.1·√2.
    let d = capsule_box_depth_m(
        &Point3::new(0.6, -2.0, 0.6),
        &Point3::new(0.6, 2.0, 0.6),
        0.2,
        &h,
    );
    assert_relative_eq!(d, 0.2 - 0.1 * 2f64.sqrt(), epsilon = 1e-9);
    // Right through the middle: shortest way out is 0.5 m + radius along y or z.
    let d = capsule_box_depth_m(
        &Point3::new(-2.0, 0.0, 0.0),
        &Point3::new(2.0, 0.0, 0.0),
        0.05,
        &h,
    );
    assert_relative_eq!(d, 0.55, epsilon = 1e-12);
    // A degenerate capsule (a ball) 0.01 m from a face.
    let d = capsule_box_depth_m(
        &Point3::new(0.0, 0.51, 0.0),
        &Point3::new(0.0, 0.51, 0.0),
        0.05,
        &h,
    );
    assert_relative_eq!(d, 0.04, epsilon = 1e-12);
}

/// Support function of the box with half extents `h` centred at the origin.
fn box_support(h: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
    h.x * n.x.abs() + h.y * n.y.abs() + h.z * n.z.abs()
}

/// Minimum of `f` over unit directions: a Fibonacci-sphere scan, then around each of the best
/// few samples a shrinking 21 × 21 grid search in the tangent plane (robust on the ridges of
/// a support function, where a gradient or pattern search stalls).
fn min_over_sphere(f: impl Fn(&Vector3<f64>) -> f64) -> f64 {
    let n = 20_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut samples: Vec<(f64, Vector3<f64>)> = (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let (s, p) = ((1.0 - z * z).sqrt(), golden * i as f64);
            let d = Vector3::new(s * p.cos(), s * p.sin(), z);
            (f(&d), d)
        })
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = f64::INFINITY;
    for &(mut value, mut dir) in samples.iter().take(8) {
        let mut size = 0.05;
        while size > 1e-9 {
            let helper = if dir.x.abs() < 0.6 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let u = dir.cross(&helper).normalize();
            let v = dir.cross(&u);
            let centre = dir;
            for i in -10..=10 {
                for j in -10..=10 {
                    let d = (centre + u * (size * i as f64 / 10.0) + v * (size * j as f64 / 10.0))
                        .normalize();
                    let w = f(&d);
                    if w < value {
                        (value, dir) = (w, d);
                    }
                }
            }
            size *= 0.3;
        }
        best = best.min(value);
    }
    best
}

/// Distance from a point to the box with half extents `h` centred at the origin (0 inside).
fn point_box_distance_m(p: &Point3<f64>, h: &Vector3<f64>) -> f64 {
    (p.coords.abs() - h).sup(&Vector3::zeros()).norm()
}

fn point(v: [f64; 3]) -> Point3<f64> {
    Point3::new(v[0], v[1], v[2])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Signed distance of two convex sets = −min over n of (h_A(n) + h_B(−n)); the capsule
    /// depth is r minus the segment's signed distance.
    #[test]
    fn capsule_box_depth_matches_the_support_function_minimum(
        h in prop::array::uniform3(0.05f64..0.5),
        a in prop::array::uniform3(-0.9f64..0.9),
        b in prop::array::uniform3(-0.9f64..0.9),
        r in 0.01f64..0.3,
    ) {
        let (h, a, b) = (Vector3::from(h), point(a), point(b));
        let overlap = |n: &Vector3<f64>| box_support(&h, n) + (-a.coords.dot(n)).max(-b.coords.dot(n));
        // Every direction gives an upper bound; the sphere search can stall on a ridge, so
        // the theory's candidate directions (box normals, segment × box axes) are evaluated
        // with the same support functions too, and the smaller bound is the reference.
        let seg = b - a;
        let mut candidates = vec![Vector3::x(), Vector3::y(), Vector3::z()];
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let c = seg.cross(&axis);
            if c.norm() > 1e-12 {
                candidates.push(c.normalize());
            }
        }
        let by_axes = candidates.iter().flat_map(|c| [overlap(c), overlap(&-c)]).fold(f64::INFINITY, f64::min);
        let min_overlap = min_over_sphere(overlap).min(by_axes);
        let expected = (r + min_overlap).max(0.0);
        let got = capsule_box_depth_m(&a, &b, r, &h);
        // 1e-4: the resolution of the reference search on the ridges of the support function.
        prop_assert!((got - expected).abs() < 1e-4, "got {got}, expected {expected}");
    }

    #[test]
    fn box_box_depth_matches_the_support_function_minimum(
        h1 in prop::array::uniform3(0.05f64..0.5),
        h2 in prop::array::uniform3(0.05f64..0.5),
        c in prop::array::uniform3(-0.8f64..0.8),
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -3.0f64..3.0,
    ) {
        let (h1, h2) = (Vector3::from(h1), Vector3::from(h2));
        let rotation = nalgebra::Rotation3::new(Vector3::from(axis).normalize() * angle);
        let pose = Pose::from_parts(Translation3::from(Vector3::from(c)), rotation);
        let overlap = |n: &Vector3<f64>| {
            box_support(&h1, n) + box_support(&h2, &(rotation.inverse() * n)) - n.dot(&pose.translation.vector)
        };
        // The sphere search can stall on a ridge of the support function; the separating
        // axis theorem's 15 candidates (both boxes' face normals, the cross products of
        // their edges) are evaluated with the same support functions, and the smaller bound
        // is the reference.
        let own = [Vector3::x(), Vector3::y(), Vector3::z()];
        let other = own.map(|e| rotation * e);
        let mut candidates: Vec<Vector3<f64>> = own.iter().chain(&other).copied().collect();
        for a in &own {
            for b in &other {
                let c = a.cross(b);
                if c.norm() > 1e-12 {
                    candidates.push(c.normalize());
                }
            }
        }
        let by_axes = candidates.iter().flat_map(|c| [overlap(c), overlap(&-c)]).fold(f64::INFINITY, f64::min);
        let min_overlap = min_over_sphere(overlap).min(by_axes);
        let got = box_box_depth_m(&pose, &h1, &h2);
        prop_assert!((got - min_overlap.max(0.0)).abs() < 1e-5, "got {got}, expected {min_overlap}");
    }

    #[test]
    fn platform_depth_does_not_depend_on_where_the_pair_stands(
        x in -0.5f64..1.0, y in 0.0f64..3.0, theta in -3.0f64..3.0, dx in -0.6f64..0.6,
    ) {
        // The same relative placement anywhere in the workspace gives the same depth.
        let model = RobotModel::vincitech();
        let rel = Vector3::new(dx, 0.2, 0.0);
        let (s, c) = theta.sin_cos();
        let world_rel = Vector3::new(c * rel.x - s * rel.y, s * rel.x + c * rel.y, 0.0);
        let place = |px: f64, py: f64| {
            let (ws, obs) = world(&[([px + world_rel.x, py + world_rel.y, theta + 0.3], SMALL)]);
            collision_world(&ws, &obs).platform_penetration(&model, &platform(px, py, theta)).depth_m
        };
        let here = place(x, y);
        let there = place(x + 0.5, y + 0.7);
        prop_assert!((here - there).abs() < 1e-9);
    }

    /// The signed distance of a capsule and a box is minus the same support-function minimum
    /// (separated or not), and never above it: it is a lower bound.
    #[test]
    fn capsule_box_distance_is_minus_the_support_function_minimum(
        h in prop::array::uniform3(0.05f64..0.5),
        a in prop::array::uniform3(-1.5f64..1.5),
        b in prop::array::uniform3(-1.5f64..1.5),
        r in 0.01f64..0.3,
    ) {
        let (h, a, b) = (Vector3::from(h), point(a), point(b));
        let overlap = |n: &Vector3<f64>| box_support(&h, n) + (-a.coords.dot(n)).max(-b.coords.dot(n));
        let seg = b - a;
        let mut candidates = vec![Vector3::x(), Vector3::y(), Vector3::z()];
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            let c = seg.cross(&axis);
            if c.norm() > 1e-12 {
                candidates.push(c.normalize());
            }
        }
        let by_axes = candidates.iter().flat_map(|c| [overlap(c), overlap(&-c)]).fold(f64::INFINITY, f64::min);
        let got = capsule_box_distance_m(&a, &b, r, &h, 10.0);
        // Any pair of points gives an upper bound on the distance: the certified value must
        // not exceed it. The point–box distance is 1-Lipschitz along the segment, so the
        // dense sampling's minimum is also within half a sample spacing of the true one.
        let upper = (0..=2000)
            .map(|k| point_box_distance_m(&(a + (b - a) * (k as f64 / 2000.0)), &h))
            .fold(f64::INFINITY, f64::min) - r;
        if upper + r > 1e-9 {
            prop_assert!(got <= upper + 1e-12, "not a lower bound: {got} > {upper}");
            let lower = upper - (b - a).norm() / 4000.0 - 2e-9;
            prop_assert!(got >= lower, "got {got}, the sampling bounds it below by {lower}");
        } else {
            let expected = -min_over_sphere(overlap).min(by_axes) - r;
            prop_assert!((got - expected).abs() < 1e-4, "got {got}, expected {expected}");
        }
        // Capped: anything at or beyond the cap is reported as at least the cap, never more
        // than the true distance.
        let capped = capsule_box_distance_m(&a, &b, r, &h, 0.05);
        prop_assert!(capped <= got + 1.01e-6, "capped {capped} > {got}");
        prop_assert!(capped >= got.min(0.05) - 1e-12, "capped {capped} below min(cap, {got})");
    }

    #[test]
    fn box_box_distance_is_minus_the_support_function_minimum(
        h1 in prop::array::uniform3(0.05f64..0.5),
        h2 in prop::array::uniform3(0.05f64..0.5),
        c in prop::array::uniform3(-1.5f64..1.5),
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -3.0f64..3.0,
    ) {
        let (h1, h2) = (Vector3::from(h1), Vector3::from(h2));
        let rotation = nalgebra::Rotation3::new(Vector3::from(axis).normalize() * angle);
        let pose = Pose::from_parts(Translation3::from(Vector3::from(c)), rotation);
        let expected = -min_over_sphere(|n| {
            box_support(&h1, n) + box_support(&h2, &(rotation.inverse() * n)) - n.dot(&pose.translation.vector)
        });
        let got = box_box_distance_m(&pose, &h1, &h2, 10.0);
        prop_assert!((got - expected).abs() < 1e-4, "got {got}, expected {expected}");
        // Points of box 2's surface give upper bounds on the distance.
        let n = 24;
        let mut upper = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                for face in 0..6 {
                    let (u, v) = (2.0 * i as f64 / n as f64 - 1.0, 2.0 * j as f64 / n as f64 - 1.0);
                    let sign = if face % 2 == 0 { 1.0 } else { -1.0 };
                    let local = match face / 2 {
                        0 => Vector3::new(sign, u, v),
                        1 => Vector3::new(u, sign, v),
                        _ => Vector3::new(u, v, sign),
                    };
                    let p = pose * Point3::from(local.component_mul(&h2));
                    upper = upper.min(point_box_distance_m(&p, &h1));
                }
            }
        }
        if upper > 0.0 {
            prop_assert!(got <= upper + 1e-12, "not a lower bound: {got} > {upper}");
        }
    }
}

#[test]
fn the_platform_clearance_is_the_gap_to_the_nearest_wall_and_minus_the_depth_inside() {
    let (ws, obs) = world(&[]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    // Footprint 0.7 × 0.9 m, θ = 0: its +x face is 0.35 m from the centre; the wall at 3.
    let near = cw.platform_clearance(&model, &platform(2.5, 2.0, 0.0), 1.0);
    assert_relative_eq!(near.distance_m, 0.15, epsilon = 1e-5);
    assert_eq!(near.hit.map(|h| h.object), Some(Object::Wall(Edge::XMax)));
    let into = cw.platform_clearance(&model, &platform(2.7, 2.0, 0.0), 1.0);
    assert_relative_eq!(into.distance_m, -0.05, epsilon = 1e-9);
    // Nothing within the cap: the cap, no pair.
    let far = cw.platform_clearance(&model, &platform(0.0, 2.0, 0.0), 0.5);
    assert_eq!(far, Clearance::beyond(0.5));
}

#[test]
fn the_arm_clearance_agrees_in_sign_with_the_penetration_and_sees_the_floor() {
    let (ws, obs) = world(&[([0.5, 2.0, 0.0], [0.2, 0.2, 1.0])]);
    let cw = collision_world(&ws, &obs);
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    // The tucked arm: the tool tip about 0.12 m above the platform top.
    forward_kinematics(
        &model,
        &mut data,
        &Vector3::new(-1.0, 2.0, 0.0),
        &model.q_rest,
    );
    let rest = cw.arm_clearance(&model, &data, 1.0);
    assert!(rest.distance_m > 0.05 && rest.distance_m < 0.2, "{rest:?}");
    assert_eq!(rest.hit.map(|h| h.object), Some(Object::Platform));
    // Arm stretched down to the floor: link 4 below z = 0.
    let down = Vector6::new(0.0, -0.3, 2.8, 0.0, 1.5, 0.0);
    forward_kinematics(&model, &mut data, &Vector3::new(-1.0, 2.0, 0.0), &down);
    let c = cw.arm_clearance(&model, &data, 1.0);
    let p = cw.arm_penetration(&model, &data);
    assert_eq!(c.distance_m < 0.0, p.depth_m > 0.0, "{c:?} {p:?}");
    if p.depth_m > 0.0 {
        assert_relative_eq!(-c.distance_m, p.depth_m, epsilon = 1e-9);
    }
}
