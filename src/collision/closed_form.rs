//! Distances between the primitive shapes in closed form, for the separated case that the
//! planner's clearance queries meet at almost every sample: a segment and an axis-aligned box,
//! and two upright boxes (both standing with their z axes parallel, as the walls, the obstacles
//! and the platform do). Overlapping shapes are left to the separating-axis depths of
//! [`super::primitives`].

use nalgebra::{Point3, Vector3};

/// Rounding allowance [m] subtracted from a closed-form distance where a certified lower
/// bound is needed: the formulas are exact, their floating-point evaluation is not.
pub(crate) const CLOSED_FORM_TOLERANCE_M: f64 = 1e-9;

/// Squared distance from `p` to the box `[−h, h]` (0 inside).
#[inline]
fn point_box_distance_sq(p: &Vector3<f64>, half_m: &Vector3<f64>) -> f64 {
    (0..3)
        .map(|i| {
            let out = (p[i].abs() - half_m[i]).max(0.0);
            out * out
        })
        .sum()
}

/// Distance [m] from the segment `a`–`b` to the box with half extents `half_m` centred at the
/// origin and aligned with the axes of the frame `a` and `b` are given in; 0 when they meet.
///
/// Along p(t) = a + t (b − a), t ∈ [0, 1], the squared distance
/// f(t) = Σᵢ max(|pᵢ(t)| − hᵢ, 0)² is convex, and between the (at most six) parameters where a
/// coordinate crosses a face plane pᵢ = ±hᵢ each term keeps its form — 0 or (pᵢ(t) ∓ hᵢ)² —
/// so f is one quadratic per piece. The minimum is the smallest of the pieces' minima: each
/// piece's parabola vertex clamped to the piece.
pub(crate) fn segment_box_distance_m(
    a: &Point3<f64>,
    b: &Point3<f64>,
    half_m: &Vector3<f64>,
) -> f64 {
    let (a, d) = (a.coords, b - a);
    let mut breaks = [0.0f64; 8];
    breaks[1] = 1.0;
    let mut n = 2;
    for i in 0..3 {
        if d[i] != 0.0 {
            for plane in [-half_m[i], half_m[i]] {
                let t = (plane - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    breaks[n] = t;
                    n += 1;
                }
            }
        }
    }
    let breaks = &mut breaks[..n];
    breaks.sort_unstable_by(f64::total_cmp);
    let mut best = point_box_distance_sq(&a, half_m).min(point_box_distance_sq(&(a + d), half_m));
    for w in breaks.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let mid = 0.5 * (t0 + t1);
        // f(t) = A t² + 2 B t + C on this piece, from the axes outside their slab at `mid`.
        let (mut qa, mut qb) = (0.0, 0.0);
        for i in 0..3 {
            let x = a[i] + d[i] * mid;
            let offset = if x > half_m[i] {
                a[i] - half_m[i]
            } else if x < -half_m[i] {
                a[i] + half_m[i]
            } else {
                continue;
            };
            qa += d[i] * d[i];
            qb += d[i] * offset;
        }
        let t = if qa > 0.0 {
            (-qb / qa).clamp(t0, t1)
        } else {
            mid
        };
        best = best.min(point_box_distance_sq(&(a + d * t), half_m));
        if best == 0.0 {
            break;
        }
    }
    best.sqrt()
}

/// Squared distance from the point `(x, y)` to the rectangle `[−hx, hx] × [−hy, hy]`.
#[inline]
fn point_rect_distance_sq(x: f64, y: f64, hx: f64, hy: f64) -> f64 {
    let (dx, dy) = ((x.abs() - hx).max(0.0), (y.abs() - hy).max(0.0));
    dx * dx + dy * dy
}

/// Distance [m] between two upright boxes — box 1 with half extents `half1_m` centred at the
/// origin, box 2 with half extents `half2_m` centred at `centre2_m` and turned by the angle
/// whose cosine and sine are `cos`, `sin` about z — or `None` when they overlap.
///
/// Each box is a rectangle times a z interval, so the squared distance is the rectangles'
/// squared distance in the plane plus the intervals' squared gap. Two rectangles are apart
/// exactly when one of their four edge normals separates them; then the closest pair of
/// points has a corner of one of them, so the planar distance is the smallest distance of a
/// corner from the other rectangle.
pub(crate) fn upright_box_box_distance_m(
    centre2_m: &Vector3<f64>,
    cos: f64,
    sin: f64,
    half1_m: &Vector3<f64>,
    half2_m: &Vector3<f64>,
) -> Option<f64> {
    let t = centre2_m;
    let (ac, as_) = (cos.abs(), sin.abs());
    let gap_z = t.z.abs() - half1_m.z - half2_m.z;
    let along_u = cos * t.x + sin * t.y;
    let along_w = -sin * t.x + cos * t.y;
    let planar_gap = [
        t.x.abs() - half1_m.x - (ac * half2_m.x + as_ * half2_m.y),
        t.y.abs() - half1_m.y - (as_ * half2_m.x + ac * half2_m.y),
        along_u.abs() - half2_m.x - (ac * half1_m.x + as_ * half1_m.y),
        along_w.abs() - half2_m.y - (as_ * half1_m.x + ac * half1_m.y),
    ]
    .into_iter()
    .fold(f64::NEG_INFINITY, f64::max);
    if planar_gap <= 0.0 {
        return (gap_z > 0.0).then_some(gap_z);
    }
    let mut planar_sq = f64::INFINITY;
    for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        // A corner of box 2 in box 1's frame.
        let (u, w) = (sx * half2_m.x, sy * half2_m.y);
        let (x, y) = (t.x + cos * u - sin * w, t.y + sin * u + cos * w);
        planar_sq = planar_sq.min(point_rect_distance_sq(x, y, half1_m.x, half1_m.y));
        // A corner of box 1 in box 2's frame.
        let (px, py) = (sx * half1_m.x - t.x, sy * half1_m.y - t.y);
        let (x, y) = (cos * px + sin * py, -sin * px + cos * py);
        planar_sq = planar_sq.min(point_rect_distance_sq(x, y, half2_m.x, half2_m.y));
    }
    let dz = gap_z.max(0.0);
    Some((planar_sq + dz * dz).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    use parry3d_f64::query::details::distance_support_map_support_map;
    use parry3d_f64::shape::{Cuboid, Segment};
    use proptest::prelude::*;

    fn gjk_segment_box(a: &Point3<f64>, b: &Point3<f64>, half: &Vector3<f64>) -> f64 {
        let id = Isometry3::identity();
        distance_support_map_support_map(&id, &Cuboid::new(*half), &Segment::new(*a, *b))
    }

    #[test]
    fn a_segment_parallel_to_a_face_is_as_far_as_its_offset() {
        let half = Vector3::new(1.0, 1.0, 1.0);
        let d = segment_box_distance_m(
            &Point3::new(-3.0, 0.2, 1.5),
            &Point3::new(3.0, 0.2, 1.5),
            &half,
        );
        assert!((d - 0.5).abs() < 1e-15, "{d}");
    }

    #[test]
    fn a_segment_passing_an_edge_diagonally_is_nearest_at_the_edge() {
        // The line x + y = 3 at height 0 passes the edge x = y = 1 at distance 1/√2.
        let half = Vector3::new(1.0, 1.0, 1.0);
        let d = segment_box_distance_m(
            &Point3::new(3.0, 0.0, 0.0),
            &Point3::new(0.0, 3.0, 0.0),
            &half,
        );
        assert!((d - 0.5f64.sqrt()).abs() < 1e-15, "{d}");
    }

    #[test]
    fn a_segment_through_the_box_or_ending_inside_it_has_distance_zero() {
        let half = Vector3::new(0.5, 0.2, 0.3);
        let through = segment_box_distance_m(
            &Point3::new(-2.0, 0.1, 0.0),
            &Point3::new(2.0, -0.1, 0.1),
            &half,
        );
        let inside = segment_box_distance_m(
            &Point3::new(0.1, 0.0, 0.0),
            &Point3::new(3.0, 2.0, 1.0),
            &half,
        );
        assert_eq!((through, inside), (0.0, 0.0));
    }

    #[test]
    fn two_boxes_side_by_side_are_as_far_as_their_faces() {
        let d = upright_box_box_distance_m(
            &Vector3::new(3.0, 0.0, 0.0),
            1.0,
            0.0,
            &Vector3::new(1.0, 1.0, 1.0),
            &Vector3::new(0.5, 0.5, 0.5),
        );
        assert_eq!(d, Some(1.5));
    }

    #[test]
    fn a_box_turned_45_degrees_reaches_out_by_its_half_diagonal() {
        // Box 2 (half 1 × 1) turned by 45° with its centre 4 m away: its corner reaches
        // √2 m towards box 1, whose face is 1 m from the origin.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let d = upright_box_box_distance_m(
            &Vector3::new(4.0, 0.0, 0.0),
            h,
            h,
            &Vector3::new(1.0, 1.0, 1.0),
            &Vector3::new(1.0, 1.0, 1.0),
        )
        .unwrap();
        assert!((d - (3.0 - 2f64.sqrt())).abs() < 1e-14, "{d}");
    }

    #[test]
    fn crossing_boxes_overlap_even_with_every_corner_outside_the_other() {
        // A plus sign: neither box has a corner inside the other.
        let d = upright_box_box_distance_m(
            &Vector3::zeros(),
            0.0,
            1.0,
            &Vector3::new(2.0, 0.2, 1.0),
            &Vector3::new(2.0, 0.2, 1.0),
        );
        assert_eq!(d, None);
    }

    #[test]
    fn a_box_above_another_is_as_far_as_the_vertical_gap() {
        let d = upright_box_box_distance_m(
            &Vector3::new(0.3, 0.0, 3.0),
            0.6,
            0.8,
            &Vector3::new(1.0, 1.0, 1.0),
            &Vector3::new(1.0, 1.0, 0.5),
        );
        assert_eq!(d, Some(1.5));
    }

    fn point() -> impl Strategy<Value = Point3<f64>> {
        (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| Point3::new(x, y, z))
    }

    fn half() -> impl Strategy<Value = Vector3<f64>> {
        (0.05..1.0f64, 0.05..1.0f64, 0.05..1.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn the_segment_box_distance_agrees_with_gjk(a in point(), b in point(), h in half()) {
            let closed = segment_box_distance_m(&a, &b, &h);
            let gjk = gjk_segment_box(&a, &b, &h);
            prop_assert!((closed - gjk).abs() < 1e-7, "closed form {closed}, GJK {gjk}");
        }

        #[test]
        fn the_upright_box_distance_agrees_with_gjk(
            x in -3.0..3.0f64, y in -3.0..3.0f64, z in -2.0..2.0f64, yaw in -3.2..3.2f64,
            h1 in half(), h2 in half(),
        ) {
            let (sin, cos) = f64::sin_cos(yaw);
            let closed = upright_box_box_distance_m(&Vector3::new(x, y, z), cos, sin, &h1, &h2);
            let pose = Isometry3::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            );
            let gjk = distance_support_map_support_map(&pose, &Cuboid::new(h1), &Cuboid::new(h2));
            match closed {
                Some(d) => prop_assert!((d - gjk).abs() < 1e-7, "closed form {d}, GJK {gjk}"),
                None => prop_assert!(gjk < 1e-7, "reported overlapping, GJK {gjk}"),
            }
        }
    }
}
