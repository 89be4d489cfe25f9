//! Uniform time scaling of a segment: the same path and time-law shape run in `k·T` instead
//! of `T`. Then `q̇ → q̇/k` and `q̈ → q̈/k²`, and because the Newton–Euler forces (4.33) are
//! `M(q) q̈ + C(q, q̇) + g(q)` with `C` quadratic in `q̇`, `τ(k) = g + (τ − g)/k²` exactly; the
//! wheel normal forces of (A.1), linear in the floor wrench, scale the same way. So the
//! smallest admissible `k` follows in closed form from each state of the segment; jerks scale
//! by `1/k³`.

use crate::dynamics::{Coords, edge_normal_forces, rnea};
use crate::job::Job;
use crate::planning::error::PlanError;
use crate::robot::{N_JOINTS, RobotData};
use crate::trajectory::{Segment, SegmentMotion, TaskLineError, segment_jerk, segment_state};
use nalgebra::Vector6;
use rayon::prelude::*;

/// Fraction of each limit that scaling aims at, so that the peaks between the states it sees
/// stay within the limit the feasibility pass certifies.
pub const LIMIT_USE: f64 = 0.998;

/// Samples per segment of the grid on which durations are fitted to the limits
/// ([`min_time_scale`], [`super::motion_limits::kinematic_scale`]), whatever the plan's
/// `samples_per_segment`: the same job sampled more densely has the same durations (and so
/// the same cycle time), and [`LIMIT_USE`] leaves room for the peaks between its instants.
pub const TIMING_SAMPLES: usize = 101;

/// Why no time scaling makes a segment admissible.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScalingError {
    /// The robot standing still in this configuration already exceeds a torque limit.
    #[error("joint {joint} needs {torque_n_m:.2} N·m to hold the arm still, above its limit")]
    StaticTorque { joint: usize, torque_n_m: f64 },
    /// Standing still in this configuration already tips the robot.
    #[error(
        "the robot at rest loads a wheel edge with only {force_n:.1} N, below the tipping margin"
    )]
    StaticTipping { force_n: f64 },
    #[error(transparent)]
    Line(#[from] TaskLineError),
}

/// The smallest `u = 1/k²` bound that keeps `a + d·u` (with `a` the static value) within
/// `[lo, hi]`, for a state whose static value already is.
fn largest_rate(static_value: f64, dynamic: f64, lo: f64, hi: f64) -> f64 {
    if dynamic > 0.0 {
        (hi - static_value) / dynamic
    } else if dynamic < 0.0 {
        (lo - static_value) / dynamic
    } else {
        f64::INFINITY
    }
}

/// The smallest factor `k` (any positive value: below 1 the segment runs faster) by which
/// the segment's duration can be scaled so that at `2n − 1` instants uniform in time (its
/// `n` samples and the middles between them), and at the knots of a speed profile and the
/// middles between them, every motion limit of the robot (jerk limits included) and the
/// tipping margin hold, each limit used to [`LIMIT_USE`].
pub fn min_time_scale(
    job: &Job,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
) -> Result<f64, ScalingError> {
    let model = job.robot().as_ref();
    let limits = model.limits;
    let margin = job.planner().tipping_margin_n();
    let tf = segment.time_law.duration_s();
    let m = 2 * n.max(2) - 1;
    let mut q_prev = *q_hint;
    // Largest admissible 1/k² and smallest k from the first-order (velocity) limits.
    let mut u_max = f64::INFINITY;
    let mut k_velocity = 0.0f64;
    // Smallest k from the jerk limits (jerks scale by 1/k³).
    let mut k_jerk = 0.0f64;
    // The uniform instants, then (for a speed profile) its knots and the middles between
    // them, where a profile that hurries through part of the path peaks.
    // Each pass runs forward in time from the configuration before the segment, so that a
    // task line keeps its IK branch.
    let uniform = (0..m).map(|j| (j == 0, tf * j as f64 / (m - 1) as f64));
    let knots = segment
        .time_law
        .knot_times()
        .enumerate()
        .map(|(j, t)| (j == 0, t));
    for (restart, t) in uniform.chain(knots) {
        if restart {
            q_prev = *q_hint;
        }
        if limits.jerk_limited() {
            let jerk = segment_jerk(model, data, segment, t, &q_prev)?;
            let platform = jerk.fixed_rows::<2>(0).norm();
            k_jerk = k_jerk.max((platform / (limits.platform_jerk_m_s3 * LIMIT_USE)).cbrt());
            for i in 0..N_JOINTS {
                let limit = limits.joint_jerk_rad_s3[i] * LIMIT_USE;
                k_jerk = k_jerk.max((jerk[3 + i].abs() / limit).cbrt());
            }
        }
        let (q, qd, qdd) = segment_state(model, data, segment, t, &q_prev)?;
        q_prev = q.fixed_rows::<6>(3).into_owned();
        let tau = *rnea(model, data, &q, &qd, &qdd);
        let edges = edge_normal_forces(model, data);
        let tau_static = *rnea(model, data, &q, &Coords::zeros(), &Coords::zeros());
        let edges_static = edge_normal_forces(model, data);
        for (f, fs) in edges.iter().zip(edges_static) {
            if fs < margin {
                return Err(ScalingError::StaticTipping { force_n: fs });
            }
            u_max = u_max.min(largest_rate(fs, f - fs, margin, f64::INFINITY));
        }
        for i in 0..N_JOINTS {
            let limit = limits.joint_torque_n_m[i] * LIMIT_USE;
            let g = tau_static[3 + i];
            if g.abs() > limit {
                return Err(ScalingError::StaticTorque {
                    joint: i + 1,
                    torque_n_m: g,
                });
            }
            u_max = u_max.min(largest_rate(g, tau[3 + i] - g, -limit, limit));
            let v = limits.joint_velocity_rad_s[i] * LIMIT_USE;
            k_velocity = k_velocity.max(qd[3 + i].abs() / v);
        }
        let speed = qd.fixed_rows::<2>(0).norm();
        k_velocity = k_velocity.max(speed / (limits.platform_speed_m_s * LIMIT_USE));
        k_velocity = k_velocity.max(qd[2].abs() / (limits.platform_yaw_rate_rad_s * LIMIT_USE));
        let acc = qdd.fixed_rows::<2>(0).norm();
        u_max = u_max.min(limits.platform_acceleration_m_s2 * LIMIT_USE / acc);
        u_max = u_max.min(limits.platform_yaw_acceleration_rad_s2 * LIMIT_USE / qdd[2].abs());
    }
    Ok(k_velocity.max(1.0 / u_max.sqrt()).max(k_jerk))
}

/// The segment with its duration scaled by `k` (same path, same time-law shape).
pub fn scaled(segment: &Segment, k: f64) -> Segment {
    let mut out = *segment;
    out.time_law = segment.time_law.scaled(k);
    out
}

/// The segment, stretched where it breaks a motion limit or the tipping margin at the rule's
/// duration; unchanged where it keeps them (so that a robot without limits is planned as the
/// thesis plans it).
pub fn stretch_to_limits(
    job: &Job,
    data: &mut RobotData,
    segment: &Segment,
    q_hint: &Vector6<f64>,
) -> Result<Segment, ScalingError> {
    let k = min_time_scale(job, data, segment, TIMING_SAMPLES, q_hint)?;
    Ok(if k > 1.0 {
        scaled(segment, k)
    } else {
        *segment
    })
}

/// Arm configuration just before each segment (for task-line branch continuity): the end
/// configuration of the segment before it.
pub fn q_hints(job: &Job, segments: &[Segment]) -> Result<Vec<Vector6<f64>>, PlanError> {
    let model = job.robot().as_ref();
    let mut data = model.create_data();
    let mut hints = Vec::with_capacity(segments.len());
    let mut q = model.q_rest;
    for (k, s) in segments.iter().enumerate() {
        hints.push(q);
        q = match &s.motion {
            SegmentMotion::Platform { q, .. } => *q,
            SegmentMotion::Arm { path, .. } => path.eval(1.0).0,
            SegmentMotion::Line {
                line,
                outward: true,
            } => line.q_start,
            SegmentMotion::Line {
                line,
                outward: false,
            } => {
                // March along the line so that the tracked branch stays continuous.
                let mut qk = line.q_start;
                for step in 1..=20 {
                    qk = line
                        .joint_state(model, &mut data, f64::from(step) / 20.0, 0.0, 0.0, &qk)
                        .map_err(|e| PlanError::Segment {
                            segment: k,
                            task: s.task,
                            kind: s.kind,
                            reason: e.to_string(),
                        })?
                        .q;
                }
                qk
            }
        };
    }
    Ok(hints)
}

/// Every segment stretched as [`stretch_to_limits`] requires, in place: the segments in
/// parallel (each on its own), the first error in segment order.
pub fn stretch_all(job: &Job, segments: &mut [Segment]) -> Result<(), PlanError> {
    let hints = q_hints(job, segments)?;
    let stretched: Vec<Result<Segment, PlanError>> = segments
        .par_iter()
        .zip(hints.par_iter())
        .enumerate()
        .map_init(
            || job.robot().create_data(),
            |data, (k, (seg, hint))| {
                stretch_to_limits(job, data, seg, hint).map_err(|e| PlanError::Segment {
                    segment: k,
                    task: seg.task,
                    kind: seg.kind,
                    reason: format!("no duration keeps the robot's limits: {e}"),
                })
            },
        )
        .collect();
    for (seg, result) in segments.iter_mut().zip(stretched) {
        *seg = result?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{MotionLimitsSpec, RobotSpec};
    use crate::trajectory::{QuarticPath, SegmentKind, SegmentMotion, TimeLaw, segment_energy};
    use nalgebra::Vector3;

    fn job_with_limits(limits: MotionLimitsSpec) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let robot = RobotSpec {
            limits,
            ..RobotSpec::vincitech()
        };
        doc["robot"] = serde_json::to_value(robot).unwrap();
        Job::from_json_str(&doc.to_string(), &Default::default()).unwrap()
    }

    fn platform_move(job: &Job, d: f64, tf: f64) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(
                    Vector3::new(0.0, 1.5, 0.0),
                    Vector3::new(d, 1.5, 0.0),
                    Vector3::zeros(),
                ),
                q: job.robot().q_rest,
            },
            time_law: TimeLaw::linear(tf),
        }
    }

    #[test]
    fn a_speed_limit_scales_the_cubic_to_its_closed_form_duration() {
        // The cubic peaks at 1.5 d/T: a 2 m move under 1 m/s needs T = 3 s.
        let job = job_with_limits(MotionLimitsSpec {
            platform_speed_m_s: Some(1.0),
            ..Default::default()
        });
        let mut data = job.robot().create_data();
        let seg = platform_move(&job, 2.0, 2.0);
        let k = min_time_scale(&job, &mut data, &seg, 101, &job.robot().q_rest).unwrap();
        assert!((2.0 * k - 3.0 / LIMIT_USE).abs() < 1e-9, "{}", 2.0 * k);
    }

    #[test]
    fn a_torque_limit_scales_by_the_exact_inverse_square_law() {
        // Arm move: after scaling by k every torque is g + (τ − g)/k², so at the scaled
        // duration the largest torque meets the limit (at the instant that binds).
        let base = job_with_limits(MotionLimitsSpec::default());
        let model = base.robot().clone();
        let mut q_to = model.q_rest;
        q_to[1] += 0.8;
        q_to[2] -= 0.6;
        let seg = Segment {
            task: 0,
            kind: SegmentKind::ArmToTask,
            motion: SegmentMotion::Arm {
                platform: Vector3::new(0.0, 1.5, 0.0),
                path: QuarticPath::new(model.q_rest, q_to, Vector6::zeros()),
            },
            time_law: TimeLaw::linear(0.4),
        };
        let mut data = model.create_data();
        let peak = |job: &Job, seg: &Segment, data: &mut RobotData| {
            let mut worst = 0.0f64;
            let tf = seg.time_law.duration_s();
            for j in 0..=400 {
                let (q, qd, qdd) =
                    segment_state(job.robot(), data, seg, tf * j as f64 / 400.0, &q_to).unwrap();
                let tau = *rnea(job.robot(), data, &q, &qd, &qdd);
                worst = worst.max(tau[4].abs());
            }
            worst
        };
        let free_peak = peak(&base, &seg, &mut data);
        let limit = 0.6 * free_peak;
        let mut torques = vec![1e6; 6];
        torques[1] = limit;
        let job = job_with_limits(MotionLimitsSpec {
            joint_torque_n_m: Some(torques),
            ..Default::default()
        });
        let k = min_time_scale(&job, &mut data, &seg, 201, &model.q_rest).unwrap();
        assert!(k > 1.0);
        let slow = scaled(&seg, k);
        let slow_peak = peak(&job, &slow, &mut data);
        assert!(slow_peak <= limit * 1.0005, "{slow_peak} vs {limit}");
        assert!(slow_peak >= limit * 0.99, "{slow_peak} vs {limit}");
        // Slower costs no more energy.
        let e = |s: &Segment, d: &mut RobotData| {
            segment_energy(&model, d, s, &model.q_rest)
                .unwrap()
                .total_j()
        };
        assert!(e(&slow, &mut data) <= e(&seg, &mut data));
    }
}
