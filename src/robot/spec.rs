//! The robot as data: a JSON-serialisable description a job may supply. The built-in default is
//! the VinciTech mobile manipulator of Appendix B.

use super::limits::MotionLimitsSpec;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// A complete robot description. Lengths in metres, masses in kilograms, angles in radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The mobile robot platform (Table B.1, (B.1)).
    pub platform: PlatformSpec,
    /// DH rows of joints 1..6 (Table 3.1); exactly 6.
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub dh: Vec<DhRowSpec>,
    /// Massive links (Table B.2, NOTES 9); also the arm's collision capsules.
    pub links: Vec<LinkSpec>,
    /// Limits on q of joints 1..6 (Table B.3); exactly 6.
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub joint_limits: Vec<JointLimitSpec>,
    /// Rest (tucked) configuration q_rest [rad], len 6 (Appendix A, NOTES 3).
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub rest_q_rad: Vec<f64>,
    /// Magnitude of gravity [m/s²], ≥ 0, acting along −z of the world.
    #[cfg_attr(feature = "service", schema(minimum = 0.0))]
    pub gravity_m_s2: f64,
    /// Viscous wheel friction k_fric [N·s/m] of (4.34), ≥ 0; default 0 as in the thesis.
    #[serde(default)]
    #[cfg_attr(feature = "service", schema(minimum = 0.0, default = 0.0))]
    pub wheel_friction_n_s_per_m: f64,
    /// Velocity, acceleration and torque limits; each omitted limit is unbounded (the thesis
    /// states none), so only the tipping margin binds the dynamics.
    #[serde(default, skip_serializing_if = "MotionLimitsSpec::is_unbounded")]
    pub limits: MotionLimitsSpec,
}

/// The platform box; its mass is homogeneous, its centre of mass at half its height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct PlatformSpec {
    /// Footprint length along the platform x axis, L_x,1 [m], > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub length_x_m: f64,
    /// Footprint width along the platform y axis, L_y,1 [m], > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub width_y_m: f64,
    /// Box height L_4 [m], > 0; frame 0 sits on its top.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub height_m: f64,
    /// Mass m_mrp [kg], > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub mass_kg: f64,
    /// Position of frame 0 (the arm base) in the platform frame, r_m^mrp of (3.2) [m].
    #[cfg_attr(feature = "service", schema(min_items = 3, max_items = 3))]
    pub arm_base_m: [f64; 3],
}

/// One row of the DH table (Table 3.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct DhRowSpec {
    /// Link offset d along the joint axis [m].
    pub d_m: f64,
    /// Link length a [m].
    pub a_m: f64,
    /// Link twist α [rad].
    pub alpha_rad: f64,
    /// θ_off of (3.5): q = θ + θ_off.
    pub theta_offset_rad: f64,
}

/// A massive cylindrical link spanning the origins of two frames, rigidly attached to one
/// body; centre of mass at its middle, inertia of (B.2) about its own axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Name of the link (in reports).
    pub name: String,
    /// Index of the frame the link is attached to (1..6): it turns with that joint.
    #[cfg_attr(feature = "service", schema(minimum = 1, maximum = 6))]
    pub body: usize,
    /// Frame (0..6) whose origin is one end of the link.
    #[cfg_attr(feature = "service", schema(maximum = 6))]
    pub from_frame: usize,
    /// Frame (0..6) whose origin is the other end.
    #[cfg_attr(feature = "service", schema(maximum = 6))]
    pub to_frame: usize,
    /// L_m,i [m], > 0; must equal the distance between the two frame origins.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub length_m: f64,
    /// r_m,i [m], > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub radius_m: f64,
    /// Mass [kg], > 0.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub mass_kg: f64,
}

/// Limits on one joint coordinate q [rad].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct JointLimitSpec {
    /// Lowest admissible q [rad].
    pub lower_rad: f64,
    /// Highest admissible q [rad], above `lower_rad`.
    pub upper_rad: f64,
}

impl RobotSpec {
    /// The VinciTech mobile manipulator of Appendix B (Tables 3.1, B.1, B.2, B.3).
    pub fn vincitech() -> Self {
        let (l1, l2, l3, l4) = (0.1, 0.25, 0.25, 0.2);
        let deg = PI / 180.0;
        let lim = |u: f64, l: f64| JointLimitSpec {
            lower_rad: l * deg,
            upper_rad: u * deg,
        };
        let link = |name: &str, body, from_frame, to_frame, length_m, mass_kg| LinkSpec {
            name: name.to_string(),
            body,
            from_frame,
            to_frame,
            length_m,
            radius_m: 0.025,
            mass_kg,
        };
        RobotSpec {
            platform: PlatformSpec {
                length_x_m: 0.7,
                width_y_m: 0.9,
                height_m: 0.3,
                mass_kg: 30.0,
                // (3.2): [L_x,3 − L_x,2, L_y,3 − L_y,2, L_4] with Table B.1.
                arm_base_m: [0.35 - 0.035, 0.45 - 0.045, 0.3],
            },
            dh: vec![
                DhRowSpec {
                    d_m: l1,
                    a_m: 0.0,
                    alpha_rad: -FRAC_PI_2,
                    theta_offset_rad: 0.0,
                },
                DhRowSpec {
                    d_m: 0.0,
                    a_m: l2,
                    alpha_rad: 0.0,
                    theta_offset_rad: -FRAC_PI_2,
                },
                DhRowSpec {
                    d_m: 0.0,
                    a_m: 0.0,
                    alpha_rad: FRAC_PI_2,
                    theta_offset_rad: FRAC_PI_2,
                },
                DhRowSpec {
                    d_m: l3,
                    a_m: 0.0,
                    alpha_rad: -FRAC_PI_2,
                    theta_offset_rad: 0.0,
                },
                DhRowSpec {
                    d_m: 0.0,
                    a_m: 0.0,
                    alpha_rad: FRAC_PI_2,
                    theta_offset_rad: 0.0,
                },
                DhRowSpec {
                    d_m: l4,
                    a_m: 0.0,
                    alpha_rad: 0.0,
                    theta_offset_rad: 0.0,
                },
            ],
            // NOTES 9: four massive links for six joints.
            links: vec![
                link("link1", 1, 0, 1, l1, 1.0),
                link("link2", 2, 1, 2, l2, 2.0),
                link("link3", 3, 3, 4, l3, 2.0),
                link("link4", 6, 5, 6, l4, 1.0),
            ],
            joint_limits: vec![
                lim(120.0, -120.0),
                lim(15.0, -160.0),
                lim(250.0, 55.0),
                lim(180.0, -120.0),
                lim(91.0, -91.0),
                lim(180.0, -180.0),
            ],
            // NOTES 3: θ_rest = [π/2, −π/6, 2π/3, 0, π/2, 0] → q_rest = θ_rest + θ_off.
            rest_q_rad: vec![
                FRAC_PI_2,
                -2.0 * PI / 3.0,
                7.0 * PI / 6.0,
                0.0,
                FRAC_PI_2,
                0.0,
            ],
            gravity_m_s2: 9.81,
            wheel_friction_n_s_per_m: 0.0,
            limits: MotionLimitsSpec::default(),
        }
    }
}

impl Default for RobotSpec {
    fn default() -> Self {
        Self::vincitech()
    }
}
