//! The robot's motion limits on a plan ([`MotionLimits`]): platform speed, acceleration and
//! jerk, yaw rate and acceleration, joint velocities, jerks and torques — at every state the
//! feasibility pass checks and, for the polynomial platform and arm moves, certified between
//! the samples.

use crate::planning::check::kind::Check;
use crate::robot::{MotionLimits, N_JOINTS};
use crate::trajectory::{Segment, SegmentMotion};
use nalgebra::{Vector3, Vector6};

/// Report every limit a state exceeds through `f(check, excess, detail)`: the platform rate
/// and acceleration `[ẋ, ẏ, θ̇]`, `[ẍ, ÿ, θ̈]`, the joint rates q̇ and the joint torques τ of
/// the Newton–Euler model (4.33). `detail()` words the excess (the optimizer's hot path
/// never asks for it).
pub fn state_excess(
    limits: &MotionLimits,
    platform_velocity: &Vector3<f64>,
    platform_acceleration: &Vector3<f64>,
    qd: &Vector6<f64>,
    tau_arm: &Vector6<f64>,
    mut f: impl FnMut(Check, f64, &dyn Fn() -> String),
) {
    let mut scalar = |check: Check, value: f64, limit: f64, what: &str| {
        if value > limit {
            f(check, value - limit, &|| {
                format!("{what}{value:.4} > {limit}")
            });
        }
    };
    scalar(
        Check::PlatformSpeed,
        platform_velocity.xy().norm(),
        limits.platform_speed_m_s,
        "",
    );
    scalar(
        Check::PlatformAcceleration,
        platform_acceleration.xy().norm(),
        limits.platform_acceleration_m_s2,
        "",
    );
    scalar(
        Check::PlatformYawRate,
        platform_velocity.z.abs(),
        limits.platform_yaw_rate_rad_s,
        "",
    );
    scalar(
        Check::PlatformYawAcceleration,
        platform_acceleration.z.abs(),
        limits.platform_yaw_acceleration_rad_s2,
        "",
    );
    for i in 0..N_JOINTS {
        let joint = format!("joint {}: ", i + 1);
        scalar(
            Check::JointVelocity,
            qd[i].abs(),
            limits.joint_velocity_rad_s[i],
            &joint,
        );
        scalar(
            Check::JointTorque,
            tau_arm[i].abs(),
            limits.joint_torque_n_m[i],
            &joint,
        );
    }
}

/// Report the jerk limits a jerk `[x⃛, y⃛, θ⃛, q⃛_1..q⃛_6]` exceeds through
/// `f(check, excess, detail)`, as [`state_excess`] does.
pub fn jerk_excess(
    limits: &MotionLimits,
    jerk: &nalgebra::SVector<f64, 9>,
    mut f: impl FnMut(Check, f64, &dyn Fn() -> String),
) {
    let platform = jerk.fixed_rows::<2>(0).norm();
    if platform > limits.platform_jerk_m_s3 {
        let limit = limits.platform_jerk_m_s3;
        f(Check::PlatformJerk, platform - limit, &|| {
            format!("{platform:.3} > {limit}")
        });
    }
    for i in 0..N_JOINTS {
        let (value, limit) = (jerk[3 + i].abs(), limits.joint_jerk_rad_s3[i]);
        if value > limit {
            f(Check::JointJerk, value - limit, &|| {
                format!("joint {}: {value:.3} > {limit}", i + 1)
            });
        }
    }
}

/// Certified bounds of the kinematic rates a polynomial segment reaches over a time interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBound {
    pub platform_speed_m_s: f64,
    pub platform_acceleration_m_s2: f64,
    pub yaw_rate_rad_s: f64,
    pub yaw_acceleration_rad_s2: f64,
    pub joint_velocity_rad_s: Vector6<f64>,
    /// |(x⃛, y⃛)| of the platform [m/s³].
    pub platform_jerk_m_s3: f64,
    /// |q⃛_i| of the joints [rad/s³].
    pub joint_jerk_rad_s3: Vector6<f64>,
}

/// `value / limit`, 0 where the limit is unbounded (so that an unbounded jerk of a law with
/// acceleration steps asks nothing of a robot without jerk limits).
fn ratio(value: f64, limit: f64) -> f64 {
    if limit.is_finite() {
        value / limit
    } else {
        0.0
    }
}

/// The rates of `segment` over `[t_a, t_b]` are at most these: `q̇ = q'·ṡ`,
/// `q̈ = q''·ṡ² + q'·s̈` (chain rule (4.10)) and `q⃛ = q'''·ṡ³ + 3 q''·ṡ s̈ + q'·s⃛`, evaluated
/// in interval arithmetic on the Bernstein ranges of the path's derivatives and the time
/// law's ranges of ṡ, s̈ and s⃛ (a jerk is infinite across a step of s̈). `None` for task
/// lines, whose joint motion is no polynomial.
pub fn rate_bound(segment: &Segment, t_a: f64, t_b: f64) -> Option<RateBound> {
    let law = &segment.time_law;
    let (s_a, s_b) = (law.eval(t_a).0, law.eval(t_b).0);
    let r = law.rate_ranges(t_a, t_b);
    let sd = r.sd_max;
    // Interval products: [lo, hi]·[a, b] and sums, per coordinate.
    let mul = |lo: f64, hi: f64, a: f64, b: f64| {
        let p = [lo * a, lo * b, hi * a, hi * b];
        (
            p.iter().cloned().fold(f64::INFINITY, f64::min),
            p.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let accel = |(d1_lo, d1_hi): (f64, f64), (d2_lo, d2_hi): (f64, f64)| {
        let (a_lo, a_hi) = mul(d2_lo, d2_hi, r.sd_min * r.sd_min, r.sd_max * r.sd_max);
        let (b_lo, b_hi) = mul(d1_lo, d1_hi, r.sdd_min, r.sdd_max);
        (a_lo + b_lo).abs().max((a_hi + b_hi).abs())
    };
    let (sd3_lo, sd3_hi) = (r.sd_min.powi(3), r.sd_max.powi(3));
    let (sdsdd_lo, sdsdd_hi) = mul(r.sd_min, r.sd_max, r.sdd_min, r.sdd_max);
    let jerk = |(d1_lo, d1_hi): (f64, f64), (d2_lo, d2_hi): (f64, f64), (d3_lo, d3_hi)| {
        if !(r.sddd_min.is_finite() && r.sddd_max.is_finite()) {
            return f64::INFINITY;
        }
        let (a_lo, a_hi) = mul(d3_lo, d3_hi, sd3_lo, sd3_hi);
        let (b_lo, b_hi) = mul(d2_lo, d2_hi, 3.0 * sdsdd_lo, 3.0 * sdsdd_hi);
        let (c_lo, c_hi) = mul(d1_lo, d1_hi, r.sddd_min, r.sddd_max);
        (a_lo + b_lo + c_lo).abs().max((a_hi + b_hi + c_hi).abs())
    };
    match &segment.motion {
        SegmentMotion::Platform { path, .. } => {
            let ((l1, h1), (l2, h2)) = path.derivative_ranges_on(s_a, s_b);
            let (l3, h3) = path.third_derivative_range_on(s_a, s_b);
            let d1 = l1.abs().sup(&h1.abs());
            let acc = Vector3::from_fn(|i, _| accel((l1[i], h1[i]), (l2[i], h2[i])));
            let jerk =
                Vector3::from_fn(|i, _| jerk((l1[i], h1[i]), (l2[i], h2[i]), (l3[i], h3[i])));
            Some(RateBound {
                platform_speed_m_s: d1.xy().norm() * sd,
                platform_acceleration_m_s2: acc.xy().norm(),
                yaw_rate_rad_s: d1.z * sd,
                yaw_acceleration_rad_s2: acc.z,
                joint_velocity_rad_s: Vector6::zeros(),
                platform_jerk_m_s3: jerk.xy().norm(),
                joint_jerk_rad_s3: Vector6::zeros(),
            })
        }
        SegmentMotion::Arm { path, .. } => {
            let ((l1, h1), (l2, h2)) = path.derivative_ranges_on(s_a, s_b);
            let (l3, h3) = path.third_derivative_range_on(s_a, s_b);
            let d1 = l1.abs().sup(&h1.abs());
            Some(RateBound {
                platform_speed_m_s: 0.0,
                platform_acceleration_m_s2: 0.0,
                yaw_rate_rad_s: 0.0,
                yaw_acceleration_rad_s2: 0.0,
                joint_velocity_rad_s: d1 * sd,
                platform_jerk_m_s3: 0.0,
                joint_jerk_rad_s3: Vector6::from_fn(|i, _| {
                    jerk((l1[i], h1[i]), (l2[i], h2[i]), (l3[i], h3[i]))
                }),
            })
        }
        SegmentMotion::Line { .. } => None,
    }
}

/// The smallest uniform slow-down `k` (see [`crate::planning::scaled`]) after which [`rate_bound`] keeps
/// every kinematic limit on each of the `n − 1` equal time intervals of the segment: rate
/// bounds scale by `1/k`, acceleration bounds by `1/k²`, jerk bounds by `1/k³`. Below 1
/// where the limits leave room.
pub fn kinematic_scale(limits: &MotionLimits, segment: &Segment, n: usize) -> f64 {
    let tf = segment.time_law.duration_s();
    let mut k = 0.0f64;
    for i in 0..n.saturating_sub(1) {
        let (t_a, t_b) = (
            tf * i as f64 / (n - 1) as f64,
            tf * (i + 1) as f64 / (n - 1) as f64,
        );
        k = k.max(interval_scale(limits, segment, t_a, t_b, 0));
    }
    k
}

/// [`kinematic_scale`] on one interval, halved (as [`certify_rates`] does) where its bound
/// asks for a slow-down.
fn interval_scale(limits: &MotionLimits, segment: &Segment, t_a: f64, t_b: f64, depth: u32) -> f64 {
    let Some(b) = rate_bound(segment, t_a, t_b) else {
        return 0.0;
    };
    let mut k = (b.platform_speed_m_s / limits.platform_speed_m_s)
        .max(b.yaw_rate_rad_s / limits.platform_yaw_rate_rad_s)
        .max((b.platform_acceleration_m_s2 / limits.platform_acceleration_m_s2).sqrt())
        .max((b.yaw_acceleration_rad_s2 / limits.platform_yaw_acceleration_rad_s2).sqrt());
    k = k.max(ratio(b.platform_jerk_m_s3, limits.platform_jerk_m_s3).cbrt());
    for j in 0..N_JOINTS {
        k = k.max(b.joint_velocity_rad_s[j] / limits.joint_velocity_rad_s[j]);
        k = k.max(ratio(b.joint_jerk_rad_s3[j], limits.joint_jerk_rad_s3[j]).cbrt());
    }
    if k > 1.0 && depth < MAX_RATE_REFINEMENTS {
        let mid = 0.5 * (t_a + t_b);
        return interval_scale(limits, segment, t_a, mid, depth + 1).max(interval_scale(
            limits,
            segment,
            mid,
            t_b,
            depth + 1,
        ));
    }
    k
}

/// Halvings of a sample interval before a bound above a limit counts as a violation.
const MAX_RATE_REFINEMENTS: u32 = 8;

/// The largest certified excess of each kinematic limit over `[t_a, t_b]`, as
/// `(check, excess, detail)`; intervals whose bound exceeds a limit are halved up to
/// [`MAX_RATE_REFINEMENTS`] times, and the excess reported is that of the finest bound.
pub fn certify_rates(
    limits: &MotionLimits,
    segment: &Segment,
    t_a: f64,
    t_b: f64,
    out: &mut Vec<(Check, f64, String)>,
) {
    certify_rates_at(limits, segment, t_a, t_b, 0, out);
}

fn certify_rates_at(
    limits: &MotionLimits,
    segment: &Segment,
    t_a: f64,
    t_b: f64,
    depth: u32,
    out: &mut Vec<(Check, f64, String)>,
) {
    let Some(b) = rate_bound(segment, t_a, t_b) else {
        return;
    };
    let mut excess: Vec<(Check, f64, String)> = Vec::new();
    // An unbounded jerk is an acceleration step, which `Check::AccelerationStep` reports.
    let mut one = |check, value: f64, limit: f64, what: String| {
        if value > limit && value.is_finite() {
            excess.push((check, value - limit, what));
        }
    };
    one(
        Check::PlatformSpeed,
        b.platform_speed_m_s,
        limits.platform_speed_m_s,
        String::new(),
    );
    one(
        Check::PlatformAcceleration,
        b.platform_acceleration_m_s2,
        limits.platform_acceleration_m_s2,
        String::new(),
    );
    one(
        Check::PlatformYawRate,
        b.yaw_rate_rad_s,
        limits.platform_yaw_rate_rad_s,
        String::new(),
    );
    one(
        Check::PlatformYawAcceleration,
        b.yaw_acceleration_rad_s2,
        limits.platform_yaw_acceleration_rad_s2,
        String::new(),
    );
    one(
        Check::PlatformJerk,
        b.platform_jerk_m_s3,
        limits.platform_jerk_m_s3,
        String::new(),
    );
    for i in 0..N_JOINTS {
        one(
            Check::JointVelocity,
            b.joint_velocity_rad_s[i],
            limits.joint_velocity_rad_s[i],
            format!("joint {}", i + 1),
        );
        one(
            Check::JointJerk,
            b.joint_jerk_rad_s3[i],
            limits.joint_jerk_rad_s3[i],
            format!("joint {}", i + 1),
        );
    }
    if excess.is_empty() {
        return;
    }
    if depth >= MAX_RATE_REFINEMENTS {
        for (check, amount, what) in excess {
            let detail = if what.is_empty() {
                "between samples".to_string()
            } else {
                format!("{what} between samples")
            };
            out.push((check, amount, detail));
        }
        return;
    }
    let mid = 0.5 * (t_a + t_b);
    certify_rates_at(limits, segment, t_a, mid, depth + 1, out);
    certify_rates_at(limits, segment, mid, t_b, depth + 1, out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::RobotModel;
    use crate::trajectory::{QuarticPath, SegmentKind, TimeLaw};

    fn platform_move(d: f64, tf: f64) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(
                    Vector3::zeros(),
                    Vector3::new(d, 0.0, 0.0),
                    Vector3::zeros(),
                ),
                q: RobotModel::vincitech().q_rest,
            },
            time_law: TimeLaw::linear(tf),
        }
    }

    fn limits_with_speed(v: f64) -> MotionLimits {
        MotionLimits {
            platform_speed_m_s: v,
            ..MotionLimits::UNBOUNDED
        }
    }

    #[test]
    fn the_cubic_peaks_at_one_and_a_half_times_its_mean_speed_between_samples() {
        // d(3τ² − 2τ³) peaks at 1.5 d/tf at τ = ½: 1.5 m/s for 2 m in 2 s. Samples at
        // τ = 0.4 and 0.6 see only 1.44 m/s; the certificate finds the peak between them.
        let seg = platform_move(2.0, 2.0);
        let mut out = Vec::new();
        certify_rates(&limits_with_speed(1.45), &seg, 0.8, 1.2, &mut out);
        let (check, amount, _) =
            out.iter()
                .cloned()
                .fold((Check::PlatformSpeed, 0.0, String::new()), |a, b| {
                    if b.1 > a.1 { b } else { a }
                });
        assert_eq!(check, Check::PlatformSpeed);
        assert!((amount - 0.05).abs() < 2e-3, "{amount}");
        out.clear();
        certify_rates(&limits_with_speed(1.501), &seg, 0.0, 2.0, &mut out);
        assert!(out.is_empty(), "{out:?}");
    }

    #[test]
    fn a_state_beyond_a_joint_torque_names_the_joint_and_the_excess() {
        let limits = MotionLimits {
            joint_torque_n_m: [10.0; 6],
            ..MotionLimits::UNBOUNDED
        };
        let mut tau = Vector6::zeros();
        tau[2] = -12.5;
        let mut seen = Vec::new();
        state_excess(
            &limits,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector6::zeros(),
            &tau,
            |c, a, d| seen.push((c, a, d())),
        );
        assert_eq!(seen.len(), 1);
        assert_eq!(seen[0].0, Check::JointTorque);
        assert!((seen[0].1 - 2.5).abs() < 1e-12);
        assert!(seen[0].2.starts_with("joint 3"), "{}", seen[0].2);
    }
}
