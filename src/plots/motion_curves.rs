//! The curves of the motion plot, taken from a plan's samples: the joint rates, and the
//! platform's speed, yaw rate, acceleration and yaw acceleration as magnitudes — the
//! quantities the robot's motion limits bound.

use crate::robot::N_JOINTS;
use crate::trajectory::Sample;

/// `(t [s], value)` points of one quantity, in time order.
pub type Curve = Vec<(f64, f64)>;

/// The quantities of the motion plot over time.
///
/// A sample with a non-finite time, or with a time before the last kept sample, is left out
/// of every curve; a non-finite value is left out of its own curve alone.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MotionCurves {
    /// q̇_i of joints 1..6, signed [rad/s].
    pub joint_rate: [Curve; N_JOINTS],
    /// Speed of the platform centre over the floor |(ẋ, ẏ)| [m/s].
    pub speed: Curve,
    /// Yaw rate of the platform |θ̇| [rad/s].
    pub yaw_rate: Curve,
    /// Acceleration of the platform centre over the floor |(ẍ, ÿ)| [m/s²].
    pub acceleration: Curve,
    /// Yaw acceleration of the platform |θ̈| [rad/s²].
    pub yaw_acceleration: Curve,
}

impl MotionCurves {
    /// The curves of `samples`.
    pub fn of(samples: &[Sample]) -> Self {
        let mut curves = MotionCurves::default();
        let mut last_t = f64::NEG_INFINITY;
        for s in samples {
            let t = s.t_s;
            if !t.is_finite() || t < last_t {
                continue;
            }
            last_t = t;
            let push = |curve: &mut Curve, value: f64| {
                if value.is_finite() {
                    curve.push((t, value));
                }
            };
            for (curve, qd) in curves.joint_rate.iter_mut().zip(s.qd.iter()) {
                push(curve, *qd);
            }
            let (v, a) = (s.platform_velocity, s.platform_acceleration);
            push(&mut curves.speed, v.x.hypot(v.y));
            push(&mut curves.yaw_rate, v.z.abs());
            push(&mut curves.acceleration, a.x.hypot(a.y));
            push(&mut curves.yaw_acceleration, a.z.abs());
        }
        curves
    }

    /// Every curve, joints first.
    pub fn all(&self) -> impl Iterator<Item = &Curve> {
        self.joint_rate.iter().chain([
            &self.speed,
            &self.yaw_rate,
            &self.acceleration,
            &self.yaw_acceleration,
        ])
    }

    /// The time of the last point of any curve [s]; `None` when every curve is empty.
    pub fn end_s(&self) -> Option<f64> {
        self.all()
            .filter_map(|c| c.last().map(|p| p.0))
            .reduce(f64::max)
    }
}

/// The largest |value| of `curve`; 0 for an empty curve.
pub fn peak(curve: &[(f64, f64)]) -> f64 {
    curve.iter().fold(0.0, |m, p| m.max(p.1.abs()))
}
