//! The robot's motion limits: platform speed, acceleration and jerk (translation), yaw rate
//! and acceleration, joint velocities, jerks and torques. Every limit is optional in the robot document; an
//! omitted limit is unbounded, because the thesis states none (Appendix B gives only the
//! joint position limits of Table B.3, and tipping is the only dynamic limit it applies).

use super::N_JOINTS;
use crate::validation::Validator;
use serde::{Deserialize, Serialize};

/// The limits as the robot document states them; `null` or absent is unbounded.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct MotionLimitsSpec {
    /// Largest speed of the platform centre over the floor, |(ẋ, ẏ)| [m/s], > 0; `null`
    /// (default): unbounded.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub platform_speed_m_s: Option<f64>,
    /// Largest acceleration of the platform centre over the floor, |(ẍ, ÿ)| [m/s²], > 0;
    /// `null` (default): unbounded.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub platform_acceleration_m_s2: Option<f64>,
    /// Largest yaw rate of the platform |θ̇| [rad/s], > 0; `null` (default): unbounded.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub platform_yaw_rate_rad_s: Option<f64>,
    /// Largest yaw acceleration of the platform |θ̈| [rad/s²], > 0; `null` (default):
    /// unbounded.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub platform_yaw_acceleration_rad_s2: Option<f64>,
    /// Largest |q̇_i| of joints 1..6 [rad/s], six values > 0; `null` (default): unbounded.
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub joint_velocity_rad_s: Option<Vec<f64>>,
    /// Largest |τ_i| of joints 1..6 from the Newton–Euler model (4.33) [N·m], six values > 0;
    /// `null` (default): unbounded.
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub joint_torque_n_m: Option<Vec<f64>>,
    /// Largest |q⃛_i| of joints 1..6 [rad/s³], six values > 0; `null` (default): unbounded.
    /// A stated jerk limit (this or `platform_jerk_m_s3`) makes every plan's
    /// accelerations continuous: every segment then follows the smooth time law, which leaves
    /// and reaches rest with zero acceleration.
    #[cfg_attr(feature = "service", schema(min_items = 6, max_items = 6))]
    pub joint_jerk_rad_s3: Option<Vec<f64>>,
    /// Largest jerk of the platform centre over the floor, |(x⃛, y⃛)| [m/s³], > 0; `null`
    /// (default): unbounded.
    #[cfg_attr(feature = "service", schema(exclusive_minimum = 0.0))]
    pub platform_jerk_m_s3: Option<f64>,
}

impl MotionLimitsSpec {
    /// Whether no limit is stated (the document may then omit the object).
    pub fn is_unbounded(&self) -> bool {
        *self == Self::default()
    }
}

/// The limits of a model; `f64::INFINITY` where the document states none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    pub platform_speed_m_s: f64,
    pub platform_acceleration_m_s2: f64,
    pub platform_yaw_rate_rad_s: f64,
    pub platform_yaw_acceleration_rad_s2: f64,
    pub joint_velocity_rad_s: [f64; N_JOINTS],
    pub joint_torque_n_m: [f64; N_JOINTS],
    pub joint_jerk_rad_s3: [f64; N_JOINTS],
    pub platform_jerk_m_s3: f64,
}

impl MotionLimits {
    /// No limit at all.
    pub const UNBOUNDED: MotionLimits = MotionLimits {
        platform_speed_m_s: f64::INFINITY,
        platform_acceleration_m_s2: f64::INFINITY,
        platform_yaw_rate_rad_s: f64::INFINITY,
        platform_yaw_acceleration_rad_s2: f64::INFINITY,
        joint_velocity_rad_s: [f64::INFINITY; N_JOINTS],
        joint_torque_n_m: [f64::INFINITY; N_JOINTS],
        joint_jerk_rad_s3: [f64::INFINITY; N_JOINTS],
        platform_jerk_m_s3: f64::INFINITY,
    };

    /// The limits of a spec that [`check_limits_spec`] accepted.
    pub fn from_spec(spec: &MotionLimitsSpec) -> Self {
        let one = |x: Option<f64>| x.unwrap_or(f64::INFINITY);
        let six = |x: &Option<Vec<f64>>| match x {
            Some(v) => std::array::from_fn(|i| v[i]),
            None => [f64::INFINITY; N_JOINTS],
        };
        MotionLimits {
            platform_speed_m_s: one(spec.platform_speed_m_s),
            platform_acceleration_m_s2: one(spec.platform_acceleration_m_s2),
            platform_yaw_rate_rad_s: one(spec.platform_yaw_rate_rad_s),
            platform_yaw_acceleration_rad_s2: one(spec.platform_yaw_acceleration_rad_s2),
            joint_velocity_rad_s: six(&spec.joint_velocity_rad_s),
            joint_torque_n_m: six(&spec.joint_torque_n_m),
            joint_jerk_rad_s3: six(&spec.joint_jerk_rad_s3),
            platform_jerk_m_s3: one(spec.platform_jerk_m_s3),
        }
    }

    /// Every limit multiplied by `fraction`.
    pub fn scaled(&self, fraction: f64) -> Self {
        let six = |x: [f64; N_JOINTS]| x.map(|v| v * fraction);
        MotionLimits {
            platform_speed_m_s: self.platform_speed_m_s * fraction,
            platform_acceleration_m_s2: self.platform_acceleration_m_s2 * fraction,
            platform_yaw_rate_rad_s: self.platform_yaw_rate_rad_s * fraction,
            platform_yaw_acceleration_rad_s2: self.platform_yaw_acceleration_rad_s2 * fraction,
            joint_velocity_rad_s: six(self.joint_velocity_rad_s),
            joint_torque_n_m: six(self.joint_torque_n_m),
            joint_jerk_rad_s3: six(self.joint_jerk_rad_s3),
            platform_jerk_m_s3: self.platform_jerk_m_s3 * fraction,
        }
    }

    /// Whether a jerk limit is stated: plans must then have continuous accelerations.
    pub fn jerk_limited(&self) -> bool {
        self.platform_jerk_m_s3.is_finite() || self.joint_jerk_rad_s3.iter().any(|j| j.is_finite())
    }

    /// Whether any velocity, acceleration, jerk or torque limit is finite.
    pub fn any(&self) -> bool {
        *self != Self::UNBOUNDED
    }

    /// The document names of the limits left unbounded among the six a fastest motion needs
    /// (empty when all of them are stated; the jerk limits are optional).
    /// Without all of them a fastest motion is not physical: an unbounded platform speed, yaw
    /// rate or joint velocity lets a move take no time, and with no torque or acceleration
    /// limit only the tipping margin bounds how hard a drive pushes.
    pub fn unstated(&self) -> Vec<&'static str> {
        let mut out = Vec::new();
        for (name, value) in [
            ("platform_speed_m_s", self.platform_speed_m_s),
            (
                "platform_acceleration_m_s2",
                self.platform_acceleration_m_s2,
            ),
            ("platform_yaw_rate_rad_s", self.platform_yaw_rate_rad_s),
            (
                "platform_yaw_acceleration_rad_s2",
                self.platform_yaw_acceleration_rad_s2,
            ),
        ] {
            if !value.is_finite() {
                out.push(name);
            }
        }
        if self.joint_velocity_rad_s.iter().any(|v| !v.is_finite()) {
            out.push("joint_velocity_rad_s");
        }
        if self.joint_torque_n_m.iter().any(|v| !v.is_finite()) {
            out.push("joint_torque_n_m");
        }
        out
    }
}

/// Every stated limit finite and positive, the joint lists six long.
pub fn check_limits_spec(v: &mut Validator, spec: &MotionLimitsSpec) {
    for (name, value) in [
        ("platform_speed_m_s", spec.platform_speed_m_s),
        (
            "platform_acceleration_m_s2",
            spec.platform_acceleration_m_s2,
        ),
        ("platform_yaw_rate_rad_s", spec.platform_yaw_rate_rad_s),
        (
            "platform_yaw_acceleration_rad_s2",
            spec.platform_yaw_acceleration_rad_s2,
        ),
        ("platform_jerk_m_s3", spec.platform_jerk_m_s3),
    ] {
        if let Some(x) = value {
            v.positive(format!("limits.{name}"), x);
        }
    }
    for (name, values) in [
        ("joint_velocity_rad_s", &spec.joint_velocity_rad_s),
        ("joint_torque_n_m", &spec.joint_torque_n_m),
        ("joint_jerk_rad_s3", &spec.joint_jerk_rad_s3),
    ] {
        if let Some(values) = values {
            let field = format!("limits.{name}");
            if v.length(&field, values.len(), N_JOINTS) {
                for (i, x) in values.iter().enumerate() {
                    v.positive(format!("{field}[{i}]"), *x);
                }
            }
        }
    }
}

/// A realistic limit set of the built-in robot for the unit tests: joint velocities 2, 2, 2,
/// 3, 3, 3 rad/s; joint torques 10, 30, 12, 3, 3, 2 N·m (about twice the largest holding
/// torque over the joint ranges); platform 1 m/s, 1 m/s², 1 rad/s, 2 rad/s².
#[cfg(test)]
pub(crate) fn realistic_limits() -> MotionLimitsSpec {
    MotionLimitsSpec {
        platform_speed_m_s: Some(1.0),
        platform_acceleration_m_s2: Some(1.0),
        platform_yaw_rate_rad_s: Some(1.0),
        platform_yaw_acceleration_rad_s2: Some(2.0),
        joint_velocity_rad_s: Some(vec![2.0, 2.0, 2.0, 3.0, 3.0, 3.0]),
        joint_torque_n_m: Some(vec![10.0, 30.0, 12.0, 3.0, 3.0, 2.0]),
        ..Default::default()
    }
}

/// [`realistic_limits`] with jerk limits: joints 20, 20, 20, 40, 40, 40 rad/s³ and the
/// platform 5 m/s³.
#[cfg(test)]
pub(crate) fn realistic_jerk_limits() -> MotionLimitsSpec {
    MotionLimitsSpec {
        joint_jerk_rad_s3: Some(vec![20.0, 20.0, 20.0, 40.0, 40.0, 40.0]),
        platform_jerk_m_s3: Some(5.0),
        ..realistic_limits()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omitted_limits_are_unbounded_and_stated_ones_are_kept() {
        let none = MotionLimits::from_spec(&MotionLimitsSpec::default());
        assert_eq!(none, MotionLimits::UNBOUNDED);
        assert!(!none.any());
        let spec: MotionLimitsSpec = serde_json::from_str(
            r#"{"platform_speed_m_s": 1.2, "joint_torque_n_m": [30, 30, 20, 5, 5, 2]}"#,
        )
        .unwrap();
        let l = MotionLimits::from_spec(&spec);
        assert_eq!(l.platform_speed_m_s, 1.2);
        assert_eq!(l.platform_acceleration_m_s2, f64::INFINITY);
        assert_eq!(l.joint_torque_n_m[2], 20.0);
        assert!(l.any());
        assert_eq!(
            l.unstated(),
            [
                "platform_acceleration_m_s2",
                "platform_yaw_rate_rad_s",
                "platform_yaw_acceleration_rad_s2",
                "joint_velocity_rad_s"
            ]
        );
        assert_eq!(none.unstated().len(), 6);
    }

    #[test]
    fn a_limit_that_is_not_positive_or_a_list_not_six_long_is_named() {
        let spec = MotionLimitsSpec {
            platform_speed_m_s: Some(0.0),
            platform_yaw_rate_rad_s: Some(f64::NAN),
            joint_velocity_rad_s: Some(vec![1.0; 5]),
            joint_torque_n_m: Some(vec![1.0, 1.0, -1.0, 1.0, 1.0, 1.0]),
            joint_jerk_rad_s3: Some(vec![1.0, 1.0, 1.0, 1.0, 1.0, f64::INFINITY]),
            platform_jerk_m_s3: Some(-2.0),
            ..Default::default()
        };
        let mut v = Validator::new();
        check_limits_spec(&mut v, &spec);
        let fields: Vec<String> = v.into_errors().into_iter().map(|e| e.field).collect();
        for f in [
            "limits.platform_speed_m_s",
            "limits.platform_yaw_rate_rad_s",
            "limits.joint_velocity_rad_s",
            "limits.joint_torque_n_m[2]",
            "limits.joint_jerk_rad_s3[5]",
            "limits.platform_jerk_m_s3",
        ] {
            assert!(fields.iter().any(|x| x == f), "{f} not in {fields:?}");
        }
    }
}
