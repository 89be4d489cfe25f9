//! [`RobotModel`]: the immutable, validated, derived form of a [`RobotSpec`].

use super::N_JOINTS;
use super::limits::MotionLimits;
use super::spec::{PlatformSpec, RobotSpec};
use crate::math::Pose;
use crate::validation::{ValidationErrors, Validator};
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Vector3, Vector6};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Validation failure of a robot description: every broken rule with its field path.
pub type ModelError = ValidationErrors;

/// One DH joint with its trigonometric constants precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhJoint {
    pub d_m: f64,
    pub a_m: f64,
    pub alpha_rad: f64,
    pub cos_alpha: f64,
    pub sin_alpha: f64,
    pub theta_offset_rad: f64,
    /// Vector from origin i−1 to origin i in frame i coordinates: `(a, d sin α, d cos α)`.
    /// It is constant because origin i−1 lies on the joint axis.
    pub child_offset_in_child: Vector3<f64>,
}

impl DhJoint {
    /// `parent_from_child = Rz(q) Tz(d) Tx(a) Rx(α)` (3.6)–(3.7).
    /// q_rad: joint coordinate [rad].
    #[inline]
    pub fn parent_from_child(&self, q_rad: f64) -> Pose {
        let (s, c) = q_rad.sin_cos();
        let (sa, ca) = (self.sin_alpha, self.cos_alpha);
        let r = Matrix3::new(c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca);
        Pose::from_parts(
            Translation3::new(self.a_m * c, self.a_m * s, self.d_m),
            Rotation3::from_matrix_unchecked(r),
        )
    }
}

/// The lumped inertial properties of one arm body (the links attached to one frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass_kg: f64,
    /// Centre of mass in the body's own frame [m].
    pub com_in_body: Vector3<f64>,
    /// Inertia about the centre of mass, in body-frame axes [kg·m²].
    pub inertia_com: Matrix3<f64>,
}

/// Collision geometry of one link: a capsule between two points fixed in its body frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkGeometry {
    pub name: String,
    /// Frame index 1..6 the capsule moves with.
    pub body: usize,
    pub start_in_body: Point3<f64>,
    pub end_in_body: Point3<f64>,
    pub radius_m: f64,
}

/// The platform box, its inertia (B.1) and wheel contact points.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    pub half_x_m: f64,
    pub half_y_m: f64,
    pub height_m: f64,
    pub mass_kg: f64,
    /// Centre of mass in the platform frame: footprint centre, half the height (L_5 = L_4/2).
    pub com_in_platform: Vector3<f64>,
    /// Inertia about the centre of mass in platform axes (B.1) [kg·m²].
    pub inertia_com: Matrix3<f64>,
    /// Wheel contact points (the footprint corners) in the platform frame, in the order
    /// (−x,−y), (+x,−y), (+x,+y), (−x,+y).
    pub wheels_in_platform: [Vector3<f64>; 4],
    /// Origin of frame 0 in the platform frame, r_m^mrp (3.2).
    pub arm_base_in_platform: Vector3<f64>,
}

/// The immutable robot model shared (by `Arc`) by every algorithm and worker.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The description this model was built from (for serialisation and reports).
    pub spec: RobotSpec,
    pub platform: Platform,
    pub dh: [DhJoint; N_JOINTS],
    /// `bodies[i]` moves with frame `i + 1`.
    pub bodies: [Body; N_JOINTS],
    pub links: Vec<LinkGeometry>,
    /// Joint limits on q [rad].
    pub q_lower: Vector6<f64>,
    pub q_upper: Vector6<f64>,
    pub q_rest: Vector6<f64>,
    pub gravity_m_s2: f64,
    pub wheel_friction: f64,
    pub arm_mass_kg: f64,
    pub total_mass_kg: f64,
    /// Sum of the arm link lengths L_m,1..4, used by the duration rule (4.31) [m].
    pub arm_length_sum_m: f64,
    /// Velocity, acceleration and torque limits (unbounded where the document states none).
    pub limits: MotionLimits,
}

const ALPHA_FAMILY: [f64; 6] = [-FRAC_PI_2, 0.0, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0];

impl RobotModel {
    /// The built-in VinciTech model of Appendix B.
    pub fn vincitech() -> Self {
        Self::from_spec(RobotSpec::vincitech()).expect("the built-in model is valid")
    }

    /// Validate `spec` and derive the model. Every broken rule is reported with its field path.
    pub fn from_spec(spec: RobotSpec) -> Result<Self, ModelError> {
        let mut v = Validator::new();
        check_platform_spec(&mut v, &spec);
        check_dh_spec(&mut v, &spec);
        check_joint_spec(&mut v, &spec);
        check_link_specs(&mut v, &spec);
        super::limits::check_limits_spec(&mut v, &spec.limits);
        if !v.is_ok() {
            return Err(ValidationErrors(v.into_errors()));
        }
        let dh = dh_joints(&spec);
        let links = link_geometry(&spec, &dh)?;
        let bodies = lump_bodies(&spec, &links);
        let platform = platform_of(&spec.platform);
        let m = spec.platform.mass_kg;
        let arm_mass: f64 = bodies.iter().map(|b| b.mass_kg).sum();
        let q_lower = Vector6::from_fn(|i, _| spec.joint_limits[i].lower_rad);
        let q_upper = Vector6::from_fn(|i, _| spec.joint_limits[i].upper_rad);
        let q_rest = Vector6::from_fn(|i, _| spec.rest_q_rad[i]);
        let arm_length_sum = spec.links.iter().map(|l| l.length_m).sum();
        Ok(RobotModel {
            platform,
            dh,
            bodies,
            links,
            q_lower,
            q_upper,
            q_rest,
            gravity_m_s2: spec.gravity_m_s2,
            wheel_friction: spec.wheel_friction_n_s_per_m,
            arm_mass_kg: arm_mass,
            total_mass_kg: arm_mass + m,
            arm_length_sum_m: arm_length_sum,
            limits: MotionLimits::from_spec(&spec.limits),
            spec,
        })
    }

    /// Tool length (distance from the wrist centre to the tool tip), L_m,4 = d_6 [m].
    pub fn tool_length_m(&self) -> f64 {
        self.dh[5].d_m
    }

    /// Height of frame 0 above the floor [m].
    pub fn arm_base_height_m(&self) -> f64 {
        self.platform.arm_base_in_platform.z
    }

    /// Whether q lies within the joint limits (inclusive).
    pub fn within_limits(&self, q: &Vector6<f64>) -> bool {
        (0..N_JOINTS).all(|i| q[i] >= self.q_lower[i] && q[i] <= self.q_upper[i])
    }

    /// Largest excess of q beyond its limits [rad]; 0 inside.
    pub fn limit_excess(&self, q: &Vector6<f64>) -> f64 {
        (0..N_JOINTS)
            .map(|i| {
                (self.q_lower[i] - q[i])
                    .max(q[i] - self.q_upper[i])
                    .max(0.0)
            })
            .fold(0.0, f64::max)
    }
}

/// Platform dimensions and mass positive, the arm base on the footprint, gravity and
/// wheel friction non-negative.
fn check_platform_spec(v: &mut Validator, spec: &RobotSpec) {
    let p = &spec.platform;
    v.positive("platform.length_x_m", p.length_x_m);
    v.positive("platform.width_y_m", p.width_y_m);
    v.positive("platform.height_m", p.height_m);
    v.positive("platform.mass_kg", p.mass_kg);
    if v.all_finite("platform.arm_base_m", &p.arm_base_m) && v.is_ok() {
        v.check(
            p.arm_base_m[0].abs() <= p.length_x_m / 2.0
                && p.arm_base_m[1].abs() <= p.width_y_m / 2.0,
            "platform.arm_base_m",
            "must lie on the platform footprint",
        );
    }
    v.non_negative("gravity_m_s2", spec.gravity_m_s2);
    v.non_negative("wheel_friction_n_s_per_m", spec.wheel_friction_n_s_per_m);
}

/// Six DH rows (3.6) of the supported arm family: the twists of [`ALPHA_FAMILY`], and the
/// zero and positive offsets the closed-form inverse kinematics (3.20)–(3.30) requires.
fn check_dh_spec(v: &mut Validator, spec: &RobotSpec) {
    let dh_ok = v.length("dh", spec.dh.len(), N_JOINTS);
    if dh_ok {
        for (i, row) in spec.dh.iter().enumerate() {
            let f = |name: &str| format!("dh[{i}].{name}");
            v.finite(f("d_m"), row.d_m);
            v.finite(f("a_m"), row.a_m);
            v.finite(f("theta_offset_rad"), row.theta_offset_rad);
            if v.finite(f("alpha_rad"), row.alpha_rad) {
                v.check(
                    (row.alpha_rad - ALPHA_FAMILY[i]).abs() < 1e-9,
                    f("alpha_rad"),
                    format!(
                        "must be {:.6} for the supported arm family (spherical wrist, closed-form IK)",
                        ALPHA_FAMILY[i]
                    ),
                );
            }
        }
        // Structure required by the closed-form inverse kinematics (3.20)–(3.30).
        for (i, name, value) in [
            (0, "a_m", spec.dh[0].a_m),
            (1, "d_m", spec.dh[1].d_m),
            (2, "d_m", spec.dh[2].d_m),
            (2, "a_m", spec.dh[2].a_m),
            (3, "a_m", spec.dh[3].a_m),
            (4, "d_m", spec.dh[4].d_m),
            (4, "a_m", spec.dh[4].a_m),
            (5, "a_m", spec.dh[5].a_m),
        ] {
            v.check(
                value == 0.0,
                format!("dh[{i}].{name}"),
                "must be 0 for the supported arm family",
            );
        }
        for (i, name, value) in [
            (0, "d_m", spec.dh[0].d_m),
            (1, "a_m", spec.dh[1].a_m),
            (3, "d_m", spec.dh[3].d_m),
            (5, "d_m", spec.dh[5].d_m),
        ] {
            v.positive(format!("dh[{i}].{name}"), value);
        }
    }
}

/// Six joint limits (Table B.3), each at most a full turn, and a rest configuration within
/// them.
fn check_joint_spec(v: &mut Validator, spec: &RobotSpec) {
    let limits_ok = v.length("joint_limits", spec.joint_limits.len(), N_JOINTS);
    if limits_ok {
        for (i, l) in spec.joint_limits.iter().enumerate() {
            let lo = v.finite(format!("joint_limits[{i}].lower_rad"), l.lower_rad);
            let hi = v.finite(format!("joint_limits[{i}].upper_rad"), l.upper_rad);
            if lo && hi {
                v.check(
                    l.lower_rad < l.upper_rad,
                    format!("joint_limits[{i}]"),
                    "lower_rad must be less than upper_rad",
                );
                v.check(
                    l.upper_rad - l.lower_rad <= TAU + 1e-9,
                    format!("joint_limits[{i}]"),
                    "range must not exceed one full turn (2π)",
                );
            }
        }
    }
    if v.length("rest_q_rad", spec.rest_q_rad.len(), N_JOINTS)
        && v.all_finite("rest_q_rad", &spec.rest_q_rad)
        && limits_ok
    {
        for (i, (q, l)) in spec.rest_q_rad.iter().zip(&spec.joint_limits).enumerate() {
            v.check(
                *q >= l.lower_rad && *q <= l.upper_rad,
                format!("rest_q_rad[{i}]"),
                "must lie within joint_limits",
            );
        }
    }
}

/// Every link positive in size and mass, attached to a body frame 1..6 between two
/// different frames 0..6.
fn check_link_specs(v: &mut Validator, spec: &RobotSpec) {
    for (k, link) in spec.links.iter().enumerate() {
        let f = |name: &str| format!("links[{k}].{name}");
        v.positive(f("length_m"), link.length_m);
        v.positive(f("radius_m"), link.radius_m);
        v.positive(f("mass_kg"), link.mass_kg);
        v.check(
            (1..=N_JOINTS).contains(&link.body),
            f("body"),
            "must be a frame index from 1 to 6",
        );
        v.check(
            link.from_frame <= N_JOINTS,
            f("from_frame"),
            "must be a frame index from 0 to 6",
        );
        v.check(
            link.to_frame <= N_JOINTS,
            f("to_frame"),
            "must be a frame index from 0 to 6",
        );
        v.check(
            link.from_frame != link.to_frame,
            f("to_frame"),
            "must differ from from_frame",
        );
    }
}

/// The DH joints of a checked spec, with exact cosines and sines of the twists.
fn dh_joints(spec: &RobotSpec) -> [DhJoint; N_JOINTS] {
    std::array::from_fn(|i| {
        let r = spec.dh[i];
        let (sa, ca) = r.alpha_rad.sin_cos();
        // Snap the ±π/2 and 0 twists so that cos/sin are exact.
        let (sa, ca) = (sa.round_if_close(), ca.round_if_close());
        DhJoint {
            d_m: r.d_m,
            a_m: r.a_m,
            alpha_rad: r.alpha_rad,
            cos_alpha: ca,
            sin_alpha: sa,
            theta_offset_rad: r.theta_offset_rad,
            child_offset_in_child: Vector3::new(r.a_m, r.d_m * sa, r.d_m * ca),
        }
    })
}

/// Each link as a capsule in the frame of its body. Both ends must be fixed in that body
/// and the given length must match them; checked at two configurations.
fn link_geometry(
    spec: &RobotSpec,
    dh: &[DhJoint; N_JOINTS],
) -> Result<Vec<LinkGeometry>, ValidationErrors> {
    // Links: endpoints must be fixed in the body frame; check at two configurations.
    let base_from_frames = |q: &Vector6<f64>| {
        let mut t = [Pose::identity(); N_JOINTS + 1];
        for i in 0..N_JOINTS {
            t[i + 1] = t[i] * dh[i].parent_from_child(q[i]);
        }
        t
    };
    let qa = Vector6::zeros();
    let qb = Vector6::new(0.7, -1.1, 1.9, 0.4, -0.8, 1.3);
    let (ta, tb) = (base_from_frames(&qa), base_from_frames(&qb));
    let mut links = Vec::new();
    let mut v = Validator::new();
    for (k, link) in spec.links.iter().enumerate() {
        let in_body = |t: &[Pose; 7], frame: usize| {
            t[link.body].inverse_transform_point(&Point3::from(t[frame].translation.vector))
        };
        let (a1, b1) = (in_body(&ta, link.from_frame), in_body(&ta, link.to_frame));
        let (a2, b2) = (in_body(&tb, link.from_frame), in_body(&tb, link.to_frame));
        if (a1 - a2).norm() > 1e-9 || (b1 - b2).norm() > 1e-9 {
            v.fail(
                format!("links[{k}].body"),
                "both frame origins must be fixed in the body the link is attached to",
            );
            continue;
        }
        let dist = (b1 - a1).norm();
        if (dist - link.length_m).abs() > 1e-6 {
            v.fail(
                format!("links[{k}].length_m"),
                format!("must equal the distance between the frame origins ({dist:.6} m)"),
            );
            continue;
        }
        links.push(LinkGeometry {
            name: link.name.clone(),
            body: link.body,
            start_in_body: a1,
            end_in_body: b1,
            radius_m: link.radius_m,
        });
    }
    v.finish(links)
}

/// The links of each body lumped into one rigid body: mass, centre of mass, and inertia
/// (B.2) about it with parallel axes.
fn lump_bodies(spec: &RobotSpec, links: &[LinkGeometry]) -> [Body; N_JOINTS] {
    // Lump the links of each body: mass, centre of mass, inertia (B.2) with parallel axes.
    std::array::from_fn(|j| {
        let members: Vec<(&LinkGeometry, f64, f64)> = links
            .iter()
            .zip(&spec.links)
            .filter(|(g, _)| g.body == j + 1)
            .map(|(g, s)| (g, s.mass_kg, s.length_m))
            .collect();
        let mass: f64 = members.iter().map(|m| m.1).sum();
        if mass == 0.0 {
            return Body {
                mass_kg: 0.0,
                com_in_body: Vector3::zeros(),
                inertia_com: Matrix3::zeros(),
            };
        }
        let com = members
            .iter()
            .map(|(g, m, _)| (g.start_in_body.coords + g.end_in_body.coords) * (0.5 * m))
            .sum::<Vector3<f64>>()
            / mass;
        let mut inertia = Matrix3::zeros();
        for (g, m, len) in &members {
            let u = (g.end_in_body - g.start_in_body) / *len;
            let r = g.radius_m;
            let transverse = m * (len * len + r * r) / 12.0; // (B.2)
            let axial = 0.5 * m * r * r; // (B.2)
            let own = Matrix3::identity() * transverse + u * u.transpose() * (axial - transverse);
            let d = (g.start_in_body.coords + g.end_in_body.coords) * 0.5 - com;
            inertia += own + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * *m;
        }
        Body {
            mass_kg: mass,
            com_in_body: com,
            inertia_com: inertia,
        }
    })
}

/// The platform box: footprint, height, mass, inertia (B.1), wheels at the corners and the
/// arm base.
fn platform_of(p: &PlatformSpec) -> Platform {
    let (lx, ly, h, m) = (p.length_x_m, p.width_y_m, p.height_m, p.mass_kg);
    let (hx, hy) = (lx / 2.0, ly / 2.0);
    Platform {
        half_x_m: hx,
        half_y_m: hy,
        height_m: h,
        mass_kg: m,
        com_in_platform: Vector3::new(0.0, 0.0, h / 2.0),
        // (B.1)
        inertia_com: Matrix3::from_diagonal(&Vector3::new(
            m * (h * h + ly * ly) / 12.0,
            m * (lx * lx + h * h) / 12.0,
            m * (lx * lx + ly * ly) / 12.0,
        )),
        wheels_in_platform: [
            Vector3::new(-hx, -hy, 0.0),
            Vector3::new(hx, -hy, 0.0),
            Vector3::new(hx, hy, 0.0),
            Vector3::new(-hx, hy, 0.0),
        ],
        arm_base_in_platform: Vector3::from(p.arm_base_m),
    }
}

trait RoundIfClose {
    fn round_if_close(self) -> Self;
}
impl RoundIfClose for f64 {
    fn round_if_close(self) -> f64 {
        let r = self.round();
        if (self - r).abs() < 1e-12 { r } else { self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_default_model_has_the_appendix_b_masses_and_inertias() {
        let m = RobotModel::vincitech();
        assert_relative_eq!(m.arm_mass_kg, 6.0);
        assert_relative_eq!(m.total_mass_kg, 36.0);
        // (B.1): I_zz = 30/12 (0.49 + 0.81)
        assert_relative_eq!(
            m.platform.inertia_com[(2, 2)],
            30.0 / 12.0 * 1.3,
            epsilon = 1e-12
        );
        // link 2 (2 kg, 0.25 m, r 0.025): transverse 2/12 (0.0625 + 0.000625), axial 0.000625.
        let b = &m.bodies[1];
        assert_relative_eq!(b.mass_kg, 2.0);
        let axis = Vector3::new(-1.0, 0.0, 0.0); // link 2 runs along −x2 from origin 2
        assert_relative_eq!(
            axis.dot(&(b.inertia_com * axis)),
            0.5 * 2.0 * 0.025 * 0.025,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            b.inertia_com[(1, 1)],
            2.0 / 12.0 * (0.0625 + 0.000625),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            b.com_in_body,
            Vector3::new(-0.125, 0.0, 0.0),
            epsilon = 1e-12
        );
        // Frames 4 and 5 carry no mass (NOTES 9).
        assert_eq!(m.bodies[3].mass_kg, 0.0);
        assert_eq!(m.bodies[4].mass_kg, 0.0);
        assert_relative_eq!(
            m.platform.arm_base_in_platform,
            Vector3::new(0.315, 0.405, 0.3),
            epsilon = 1e-12
        );
    }

    #[test]
    fn invalid_specs_are_rejected_with_the_field_and_rule() {
        let mut s = RobotSpec::vincitech();
        s.platform.mass_kg = -1.0;
        s.links[2].mass_kg = 0.0;
        s.joint_limits[1] = crate::robot::JointLimitSpec {
            lower_rad: 1.0,
            upper_rad: 0.5,
        };
        s.dh[3].d_m = f64::NAN;
        let err = RobotModel::from_spec(s).unwrap_err().to_string();
        assert!(err.contains("platform.mass_kg: must be positive"), "{err}");
        assert!(err.contains("links[2].mass_kg: must be positive"), "{err}");
        assert!(
            err.contains("joint_limits[1]: lower_rad must be less than upper_rad"),
            "{err}"
        );
        assert!(err.contains("dh[3].d_m: must be finite"), "{err}");
    }

    #[test]
    fn a_link_whose_length_disagrees_with_the_dh_table_is_rejected() {
        let mut s = RobotSpec::vincitech();
        s.links[1].length_m = 0.3;
        let err = RobotModel::from_spec(s).unwrap_err().to_string();
        assert!(
            err.contains("links[1].length_m: must equal the distance"),
            "{err}"
        );
        let mut s = RobotSpec::vincitech();
        s.links[1].body = 4;
        let err = RobotModel::from_spec(s).unwrap_err().to_string();
        assert!(
            err.contains("links[1].body: both frame origins must be fixed"),
            "{err}"
        );
    }

    #[test]
    fn a_rest_pose_outside_the_limits_and_wrong_lengths_are_rejected() {
        let mut s = RobotSpec::vincitech();
        s.rest_q_rad[4] = 3.0;
        s.dh.pop();
        let err = RobotModel::from_spec(s).unwrap_err().to_string();
        assert!(
            err.contains("rest_q_rad[4]: must lie within joint_limits"),
            "{err}"
        );
        assert!(
            err.contains("dh: must have exactly 6 elements (has 5)"),
            "{err}"
        );
    }

    #[test]
    fn the_spec_round_trips_through_json() {
        let s = RobotSpec::vincitech();
        let json = serde_json::to_string(&s).unwrap();
        let back: RobotSpec = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        let bad = json.replacen("\"gravity_m_s2\"", "\"gravity\":1,\"gravity_m_s2\"", 1);
        assert!(serde_json::from_str::<RobotSpec>(&bad).is_err());
    }
}
