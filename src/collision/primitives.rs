//! Narrow-phase penetration depths between the primitive shapes, on parry3d-f64's separating
//! axis and GJK routines (none of which allocates; the EPA fallback of `parry::query::contact`
//! does, so it is not used).

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::query::details::distance_support_map_support_map;
use parry3d_f64::query::sat;
use parry3d_f64::shape::{Cuboid, Segment};

use super::closed_form::{
    CLOSED_FORM_TOLERANCE_M, segment_box_distance_m, upright_box_box_distance_m,
};
use crate::math::Pose;

/// Depth [m] to which a capsule (segment `a`–`b`, radius `radius_m`) penetrates the box with
/// half extents `half_m` centred at the origin of the frame `a` and `b` are given in; 0 when
/// clear.
///
/// A capsule is the segment grown by its radius, so its penetration depth is
/// `r − signed distance(segment, box)`. For a segment meeting the box, the signed distance is
/// minus the segment's penetration depth, which the separating-axis test computes exactly
/// (the Minkowski difference of a box and a segment is a polytope whose face normals are the
/// box's three face normals and the cross products of the segment with the box's edges). For
/// a separated segment the distance comes from GJK.
pub(crate) fn capsule_box_depth_m(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius_m: f64,
    half_m: &Vector3<f64>,
) -> f64 {
    if segment_box_distance_m(a, b, half_m) >= radius_m {
        return 0.0;
    }
    let cuboid = Cuboid::new(*half_m);
    let segment = Segment::new(*a, *b);
    let id = Isometry3::identity();
    let faces = sat::cuboid_support_map_find_local_separating_normal_oneway(&cuboid, &segment, &id);
    let edges = sat::cuboid_segment_find_local_separating_edge_twoway(&cuboid, &segment, &id);
    let separation_m = faces.0.max(edges.0);
    if separation_m >= radius_m {
        // The separation along one axis is a lower bound on the distance.
        return 0.0;
    }
    if separation_m < 0.0 {
        return radius_m - separation_m;
    }
    let distance_m = distance_support_map_support_map(&id, &cuboid, &segment);
    (radius_m - distance_m).max(0.0)
}

/// Penetration depth [m] of two boxes with half extents `half1_m` and `half2_m`, where
/// `box1_from_box2` places box 2 in box 1's frame; 0 when clear. Separating axes: the six face
/// normals and the nine edge cross products, which is exact for two boxes.
pub(crate) fn box_box_depth_m(
    box1_from_box2: &Pose,
    half1_m: &Vector3<f64>,
    half2_m: &Vector3<f64>,
) -> f64 {
    let pos12 = isometry(box1_from_box2);
    let pos21 = pos12.inverse();
    let (c1, c2) = (Cuboid::new(*half1_m), Cuboid::new(*half2_m));
    let s1 = sat::cuboid_cuboid_find_local_separating_normal_oneway(&c1, &c2, &pos12).0;
    let s2 = sat::cuboid_cuboid_find_local_separating_normal_oneway(&c2, &c1, &pos21).0;
    let s3 = sat::cuboid_cuboid_find_local_separating_edge_twoway(&c1, &c2, &pos12).0;
    (-s1.max(s2).max(s3)).max(0.0)
}

/// Depth [m] to which a capsule reaches below the floor z = 0 (world coordinates).
#[inline]
pub(crate) fn capsule_floor_depth_m(a: &Point3<f64>, b: &Point3<f64>, radius_m: f64) -> f64 {
    (radius_m - a.z.min(b.z)).max(0.0)
}

/// The quaternion form parry uses.
pub(crate) fn isometry(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        pose.translation,
        UnitQuaternion::from_rotation_matrix(&pose.rotation),
    )
}

/// Axis-aligned bounds of a box with half extents `half_m` placed at `world_from_box`.
pub(crate) fn box_aabb(world_from_box: &Pose, half_m: &Vector3<f64>) -> (Point3<f64>, Point3<f64>) {
    let extent = world_from_box.rotation.matrix().abs() * half_m;
    let c = Point3::from(world_from_box.translation.vector);
    (c - extent, c + extent)
}

/// Whether two axis-aligned bounds overlap (closed).
#[inline]
pub(crate) fn aabbs_overlap(
    a: &(Point3<f64>, Point3<f64>),
    b: &(Point3<f64>, Point3<f64>),
) -> bool {
    (0..3).all(|i| a.0[i] <= b.1[i] && b.0[i] <= a.1[i])
}

/// Tolerance of parry's GJK distance [m]: GJK approaches the distance from above, so it is
/// lowered by this much wherever a certified lower bound is needed.
pub(crate) const GJK_TOLERANCE_M: f64 = 1e-6;

/// Signed distance [m] from a capsule (segment `a`–`b`, radius `radius_m`) to the box with
/// half extents `half_m` centred at the origin of the frame `a` and `b` are given in:
/// negative inside (minus [`capsule_box_depth_m`]), a lower bound on the gap when separated:
/// the segment's exact distance from the box in closed form less the capsule's radius and
/// the rounding allowance. A capsule whose bounding box in the box's frame keeps `cap_m` or
/// more from the box gets that bounding-box distance (a lower bound, at least `cap_m`)
/// without the closed form.
pub(crate) fn capsule_box_distance_m(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius_m: f64,
    half_m: &Vector3<f64>,
    cap_m: f64,
) -> f64 {
    let aabb_gap_sq: f64 = (0..3)
        .map(|i| {
            let g = (a[i].min(b[i]) - half_m[i])
                .max(-half_m[i] - a[i].max(b[i]))
                .max(0.0);
            g * g
        })
        .sum();
    let aabb_bound_m = aabb_gap_sq.sqrt() - CLOSED_FORM_TOLERANCE_M - radius_m;
    if aabb_bound_m >= cap_m {
        return aabb_bound_m;
    }
    let gap_m = segment_box_distance_m(a, b, half_m);
    if gap_m > 0.0 {
        return gap_m - CLOSED_FORM_TOLERANCE_M - radius_m;
    }
    // The segment meets the box: the separating-axis depth is exact.
    let cuboid = Cuboid::new(*half_m);
    let segment = Segment::new(*a, *b);
    let id = Isometry3::identity();
    let faces = sat::cuboid_support_map_find_local_separating_normal_oneway(&cuboid, &segment, &id);
    let edges = sat::cuboid_segment_find_local_separating_edge_twoway(&cuboid, &segment, &id);
    faces.0.max(edges.0).min(0.0) - radius_m
}

/// Signed distance [m] between two boxes (see [`box_box_depth_m`] for the arguments):
/// negative when they overlap (minus the penetration depth), else a lower bound on the gap.
/// Two upright boxes (box 2 turned about z alone, as every box of the world and the platform
/// are) that are apart get their distance in closed form; other poses use the separating-axis
/// bound, reported as it is for gaps of `cap_m` or more, else GJK.
pub(crate) fn box_box_distance_m(
    box1_from_box2: &Pose,
    half1_m: &Vector3<f64>,
    half2_m: &Vector3<f64>,
    cap_m: f64,
) -> f64 {
    if let Some((cos, sin)) = upright_turn(box1_from_box2)
        && let Some(d) = upright_box_box_distance_m(
            &box1_from_box2.translation.vector,
            cos,
            sin,
            half1_m,
            half2_m,
        )
    {
        return d - CLOSED_FORM_TOLERANCE_M;
    }
    let pos12 = isometry(box1_from_box2);
    let pos21 = pos12.inverse();
    let (c1, c2) = (Cuboid::new(*half1_m), Cuboid::new(*half2_m));
    let s1 = sat::cuboid_cuboid_find_local_separating_normal_oneway(&c1, &c2, &pos12).0;
    let s2 = sat::cuboid_cuboid_find_local_separating_normal_oneway(&c2, &c1, &pos21).0;
    let s3 = sat::cuboid_cuboid_find_local_separating_edge_twoway(&c1, &c2, &pos12).0;
    let separation_m = s1.max(s2).max(s3);
    if separation_m < 0.0 || separation_m >= cap_m {
        return separation_m;
    }
    let distance_m = distance_support_map_support_map(&pos12, &c1, &c2);
    distance_m.max(separation_m) - GJK_TOLERANCE_M
}

/// The cosine and sine of a rotation about z alone (an upright box seen from another), or
/// `None` for any other rotation.
fn upright_turn(pose: &Pose) -> Option<(f64, f64)> {
    let r = pose.rotation.matrix();
    let tilt = r[(0, 2)].abs() + r[(1, 2)].abs() + r[(2, 0)].abs() + r[(2, 1)].abs();
    (tilt == 0.0 && r[(2, 2)] == 1.0).then(|| (r[(0, 0)], r[(1, 0)]))
}

/// Signed height [m] of a capsule above the floor z = 0 (world coordinates): its lowest
/// point's z, negative below the floor.
#[inline]
pub(crate) fn capsule_floor_distance_m(a: &Point3<f64>, b: &Point3<f64>, radius_m: f64) -> f64 {
    a.z.min(b.z) - radius_m
}

/// The gap [m] between two axis-aligned bounds along the axis where it is largest (0 or
/// negative when they overlap): a lower bound on the distance of anything inside them.
#[inline]
pub(crate) fn aabb_gap_m(a: &(Point3<f64>, Point3<f64>), b: &(Point3<f64>, Point3<f64>)) -> f64 {
    (0..3)
        .map(|i| (a.0[i] - b.1[i]).max(b.0[i] - a.1[i]))
        .fold(f64::NEG_INFINITY, f64::max)
}
