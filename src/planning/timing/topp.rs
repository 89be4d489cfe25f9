//! Time-optimal path parametrisation (TOPP by reachability analysis, as TOPP-RA): the
//! fastest time law along a segment's fixed path that keeps the robot's motion limits and
//! the tipping margin.
//!
//! Along a fixed path `q(s)`, with `x = ṡ²` and `u = s̈`: `q̇ = q_s ṡ`, `q̈ = q_s u + q_ss x`,
//! and since the Newton–Euler forces (4.33) are `M(q) q̈ + C(q, q̇) + g(q)` with `C`
//! quadratic in `q̇`, every joint torque is `τ = a(s) u + b(s) x + c(s)` with
//! `c = τ(q, 0, 0)`, `a = τ(q, 0, q_s) − c`, `b = τ(q, q_s, q_ss) − c`; the wheel normal
//! forces of (A.1) are linear in the floor wrench and so affine in `(u, x)` the same way.
//! Velocity limits bound `x`; the platform's acceleration |(ẍ, ÿ)| ≤ a is kept by the
//! inscribed 32-gon of its disc. On the grid `s_i = i/N` each interval's `(u_i, x_i)` must keep
//! the constraints of both its end points (first-order interpolation), `x_{i+1} = x_i + 2Δs u_i`.
//! A backward pass computes the largest controllable `x` at every grid point, a forward pass
//! takes the largest admissible acceleration; the result is a [`SpeedProfile`].
//!
//! The paths have zero slope at both ends (`q_s = 0`), so no velocity limit acts there and
//! the law may leave and reach an end at `ṡ > 0`, where `q̈ = q_ss ṡ²`: only the torque,
//! acceleration and tipping rows bound it. The law is therefore physical only for a robot
//! that states every limit, and the planners use it only then ([`crate::robot::MotionLimits::unstated`]).

use super::scaling::{LIMIT_USE, TIMING_SAMPLES};
use crate::dynamics::{Coords, edge_normal_forces, rnea};
use crate::job::Job;
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{
    PROFILE_INTERVALS, Segment, SegmentMotion, SpeedProfile, TaskLineError, TimeLaw,
};
use nalgebra::Vector6;

/// Sides of the polygon inscribed in the platform's acceleration disc.
const DISC_SIDES: usize = 32;
/// Largest squared path speed considered [1/s²]; bounds the search where nothing limits.
const X_CAP: f64 = 1e12;

/// Why no time-optimal law was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToppError {
    #[error(
        "the robot cannot hold still somewhere on the path within its limits and the tipping margin"
    )]
    StaticInfeasible,
    #[error("no admissible speed profile along the path")]
    NoProfile,
    #[error(transparent)]
    Line(#[from] TaskLineError),
}

/// One constraint `a u + b x ≤ c`.
#[derive(Debug, Clone, Copy)]
struct Row {
    a: f64,
    b: f64,
    c: f64,
}

/// `(q, q_s, q_ss)` of the segment's path at path coordinate `s` (for task lines through the
/// line fraction σ(s) = 3s² − 2s³ of [`crate::trajectory::segment_state`]).
fn path_derivatives(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    s: f64,
    q_prev: &Vector6<f64>,
) -> Result<(Coords, Coords, Coords), TaskLineError> {
    let mut q = Coords::zeros();
    let mut qs = Coords::zeros();
    let mut qss = Coords::zeros();
    match &segment.motion {
        SegmentMotion::Platform { path, q: arm } => {
            let (p, dp, ddp) = path.eval(s);
            q.fixed_rows_mut::<3>(0).copy_from(&p);
            qs.fixed_rows_mut::<3>(0).copy_from(&dp);
            qss.fixed_rows_mut::<3>(0).copy_from(&ddp);
            q.fixed_rows_mut::<6>(3).copy_from(arm);
        }
        SegmentMotion::Arm { platform, path } => {
            let (p, dp, ddp) = path.eval(s);
            q.fixed_rows_mut::<3>(0).copy_from(platform);
            q.fixed_rows_mut::<6>(3).copy_from(&p);
            qs.fixed_rows_mut::<6>(3).copy_from(&dp);
            qss.fixed_rows_mut::<6>(3).copy_from(&ddp);
        }
        SegmentMotion::Line { line, outward } => {
            let sign = if *outward { -1.0 } else { 1.0 };
            let sigma = 3.0 * s * s - 2.0 * s * s * s;
            let sigma = if *outward { 1.0 - sigma } else { sigma };
            let d1 = sign * (6.0 * s - 6.0 * s * s);
            let d2 = sign * (6.0 - 12.0 * s);
            let m = line.joint_state(model, data, sigma, d1, d2, q_prev)?;
            q.fixed_rows_mut::<3>(0).copy_from(&line.platform);
            q.fixed_rows_mut::<6>(3).copy_from(&m.q);
            qs.fixed_rows_mut::<6>(3).copy_from(&m.qd);
            qss.fixed_rows_mut::<6>(3).copy_from(&m.qdd);
        }
    }
    Ok((q, qs, qss))
}

/// The constraints at one grid point, appended to `rows`; `Err` when the robot cannot even
/// hold still there.
fn point_rows(
    job: &Job,
    data: &mut RobotData,
    (q, qs, qss): &(Coords, Coords, Coords),
    rows: &mut Vec<Row>,
) -> Result<(), ToppError> {
    let model = job.robot().as_ref();
    let limits = model.limits.scaled(LIMIT_USE);
    let margin = job.planner().tipping_margin_n();
    let zero = Coords::zeros();
    let c = *rnea(model, data, q, &zero, &zero);
    let fc = edge_normal_forces(model, data);
    let a = *rnea(model, data, q, &zero, qs) - c;
    let fa = edge_normal_forces(model, data);
    let b = *rnea(model, data, q, qs, qss) - c;
    let fb = edge_normal_forces(model, data);
    for e in 0..4 {
        let (fa, fb) = (fa[e] - fc[e], fb[e] - fc[e]);
        if fc[e] < margin {
            return Err(ToppError::StaticInfeasible);
        }
        // fc + fa u + fb x ≥ margin
        rows.push(Row {
            a: -fa,
            b: -fb,
            c: fc[e] - margin,
        });
    }
    for i in 0..N_JOINTS {
        let j = 3 + i;
        let limit = limits.joint_torque_n_m[i];
        if limit.is_finite() {
            if c[j].abs() > limit {
                return Err(ToppError::StaticInfeasible);
            }
            rows.push(Row {
                a: a[j],
                b: b[j],
                c: limit - c[j],
            });
            rows.push(Row {
                a: -a[j],
                b: -b[j],
                c: limit + c[j],
            });
        }
        let v = limits.joint_velocity_rad_s[i];
        if v.is_finite() {
            rows.push(Row {
                a: 0.0,
                b: qs[j] * qs[j],
                c: v * v,
            });
        }
    }
    let v = limits.platform_speed_m_s;
    if v.is_finite() {
        rows.push(Row {
            a: 0.0,
            b: qs[0] * qs[0] + qs[1] * qs[1],
            c: v * v,
        });
    }
    let w = limits.platform_yaw_rate_rad_s;
    if w.is_finite() {
        rows.push(Row {
            a: 0.0,
            b: qs[2] * qs[2],
            c: w * w,
        });
    }
    let acc = limits.platform_acceleration_m_s2;
    if acc.is_finite() {
        let apothem = acc * (std::f64::consts::PI / DISC_SIDES as f64).cos();
        for k in 0..DISC_SIDES {
            let (sn, cs) = (std::f64::consts::TAU * k as f64 / DISC_SIDES as f64).sin_cos();
            rows.push(Row {
                a: cs * qs[0] + sn * qs[1],
                b: cs * qss[0] + sn * qss[1],
                c: apothem,
            });
        }
    }
    let alpha = limits.platform_yaw_acceleration_rad_s2;
    if alpha.is_finite() {
        rows.push(Row {
            a: qs[2],
            b: qss[2],
            c: alpha,
        });
        rows.push(Row {
            a: -qs[2],
            b: -qss[2],
            c: alpha,
        });
    }
    Ok(())
}

/// The admissible accelerations `[lo, hi]` at squared speed `x` under `rows`, or `None`.
fn u_range(rows: &[Row], x: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for r in rows {
        let rhs = r.c - r.b * x;
        if r.a > 0.0 {
            hi = hi.min(rhs / r.a);
        } else if r.a < 0.0 {
            lo = lo.max(rhs / r.a);
        } else if rhs < -1e-9 * r.c.abs().max(1.0) {
            return None;
        }
    }
    (lo <= hi + 1e-9 * hi.abs().max(1.0)).then_some((lo, hi))
}

/// The largest `x ∈ [0, X_CAP]` for which some `u` keeps `rows` (x = 0 must be admissible).
fn max_x(rows: &[Row]) -> Option<f64> {
    u_range(rows, 0.0)?;
    if u_range(rows, X_CAP).is_some() {
        return Some(X_CAP);
    }
    let (mut lo, mut hi) = (0.0f64, X_CAP);
    // Geometric bisection first (x spans many decades), then arithmetic.
    for _ in 0..200 {
        let mid = if hi / lo.max(1e-300) > 4.0 {
            (lo.max(1e-12) * hi).sqrt()
        } else {
            0.5 * (lo + hi)
        };
        if u_range(rows, mid).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    Some(lo)
}

/// The time-optimal law of `segment` along its path (its current time law is ignored);
/// `q_hint` is the arm configuration before the segment (task-line branch continuity).
///
/// Where the robot states a jerk limit, the fastest law is the smooth law of the segment's
/// shape (f = 0 for another law) at the shortest duration that keeps every limit: a speed
/// profile's path acceleration steps at its knots, which no jerk limit allows.
pub fn time_optimal_law(
    job: &Job,
    data: &mut RobotData,
    segment: &Segment,
    q_hint: &Vector6<f64>,
) -> Result<TimeLaw, ToppError> {
    let model = job.robot().as_ref();
    if model.limits.jerk_limited() {
        let fraction = segment.time_law.smooth_parts().map_or(0.0, |(_, f)| f);
        let law = TimeLaw::smooth(segment.time_law.duration_s(), fraction);
        return certified(job, data, segment, law, q_hint, true);
    }
    let n = PROFILE_INTERVALS;
    let ds = 1.0 / n as f64;
    let mut point: Vec<Vec<Row>> = Vec::with_capacity(n + 1);
    let mut q_prev = *q_hint;
    for i in 0..=n {
        let d = path_derivatives(model, data, segment, i as f64 * ds, &q_prev)?;
        q_prev = d.0.fixed_rows::<6>(3).into_owned();
        let mut rows = Vec::new();
        point_rows(job, data, &d, &mut rows)?;
        point.push(rows);
    }
    // Interval i: its own point's rows at (u, x) and the next point's at (u, x + 2Δs u).
    let interval = |i: usize, k_next: f64| -> Vec<Row> {
        let mut rows = point[i].clone();
        rows.extend(point[i + 1].iter().map(|r| Row {
            a: r.a + 2.0 * ds * r.b,
            b: r.b,
            c: r.c,
        }));
        rows.push(Row {
            a: 2.0 * ds,
            b: 1.0,
            c: k_next,
        });
        rows.push(Row {
            a: -2.0 * ds,
            b: -1.0,
            c: 0.0,
        });
        rows.push(Row {
            a: 0.0,
            b: -1.0,
            c: 0.0,
        });
        rows
    };
    let mut k_hi = vec![X_CAP; n + 1];
    k_hi[n] = max_x(&point[n]).ok_or(ToppError::NoProfile)?;
    let mut sets = Vec::with_capacity(n);
    for i in (0..n).rev() {
        let rows = interval(i, k_hi[i + 1]);
        k_hi[i] = max_x(&rows).ok_or(ToppError::NoProfile)?;
        sets.push(rows);
    }
    sets.reverse();
    let mut x = [0.0; PROFILE_INTERVALS + 1];
    x[0] = k_hi[0];
    for i in 0..n {
        let xi = x[i].min(k_hi[i]);
        x[i] = xi;
        let (lo, hi) = match u_range(&sets[i], xi) {
            Some(r) => r,
            None => (0.0, (k_hi[i + 1] - xi) / (2.0 * ds)),
        };
        let u = hi.max(lo).min((k_hi[i + 1] - xi) / (2.0 * ds));
        x[i + 1] = (xi + 2.0 * ds * u).clamp(0.0, k_hi[i + 1]);
    }
    let law = SpeedProfile::new(x)
        .map(TimeLaw::profile)
        .ok_or(ToppError::NoProfile)?;
    certified(job, data, segment, law, q_hint, false)
}

/// Rounds of [`certified`].
const CERTIFY_ROUNDS: usize = 4;

/// The law, slowed uniformly until the checks of the feasibility pass hold on it: the grid
/// keeps the constraints only at its points, and the plan must keep them between its samples
/// too. Torques and tipping are checked at the samples and the middles between them
/// ([`crate::planning::min_time_scale`]), the kinematic limits by their certified bounds over each
/// sample interval ([`super::motion_limits::kinematic_scale`]).
///
/// With `tight`, the law is also sped up where the limits leave room (`k < 1`): a smooth law
/// starts from an arbitrary duration, a profile is at its limits by construction.
fn certified(
    job: &Job,
    data: &mut RobotData,
    segment: &Segment,
    mut law: TimeLaw,
    q_hint: &Vector6<f64>,
    tight: bool,
) -> Result<TimeLaw, ToppError> {
    let limits = job.robot().limits;
    for round in 0..CERTIFY_ROUNDS {
        let mut seg = *segment;
        seg.time_law = law;
        let k_dynamics = crate::planning::min_time_scale(job, data, &seg, TIMING_SAMPLES, q_hint)
            .map_err(|e| match e {
            crate::planning::ScalingError::Line(e) => ToppError::Line(e),
            _ => ToppError::StaticInfeasible,
        })?;
        let k = k_dynamics
            .max(super::motion_limits::kinematic_scale(
                &limits,
                &seg,
                TIMING_SAMPLES,
            ))
            .max(0.0);
        let first_tight = tight && round == 0 && k > 0.0 && k.is_finite();
        if k <= 1.0 && !first_tight {
            return Ok(law);
        }
        law = law.scaled(k * (1.0 + 1e-6));
    }
    Ok(law)
}

/// Every segment with its time-optimal law, in place (arm configurations before each from
/// [`crate::planning::q_hints`]); the error names the segment.
pub fn time_optimal_all(
    job: &Job,
    segments: &mut [Segment],
) -> Result<(), crate::planning::PlanError> {
    let hints = crate::planning::q_hints(job, segments)?;
    let mut data = job.robot().create_data();
    for (k, (seg, hint)) in segments.iter_mut().zip(&hints).enumerate() {
        seg.time_law = time_optimal_law(job, &mut data, seg, hint).map_err(|e| {
            crate::planning::PlanError::Segment {
                segment: k,
                task: seg.task,
                kind: seg.kind,
                reason: format!("no time-optimal law: {e}"),
            }
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{MotionLimitsSpec, RobotSpec};
    use crate::trajectory::{QuarticPath, SegmentKind, segment_state};
    use nalgebra::Vector3;

    fn job_with(limits: MotionLimitsSpec, tipping_margin_n: f64) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["robot"] = serde_json::to_value(RobotSpec {
            limits,
            ..RobotSpec::vincitech()
        })
        .unwrap();
        doc["planner"]["tipping_margin_n"] = tipping_margin_n.into();
        Job::from_json_str(&doc.to_string(), &Default::default()).unwrap()
    }

    fn straight(job: &Job, d: f64) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(
                    Vector3::new(0.0, 1.5, 0.3),
                    Vector3::new(d * 0.3f64.cos(), 1.5 + d * 0.3f64.sin(), 0.3),
                    Vector3::zeros(),
                ),
                q: job.robot().q_rest,
            },
            time_law: TimeLaw::linear(1.0),
        }
    }

    /// Peak speed and acceleration of the platform along `seg` at 2000 instants.
    fn peaks(job: &Job, seg: &Segment) -> (f64, f64) {
        let mut data = job.robot().create_data();
        let tf = seg.time_law.duration_s();
        let (mut v, mut a) = (0.0f64, 0.0f64);
        for k in 0..=2000 {
            let (_, qd, qdd) = segment_state(
                job.robot(),
                &mut data,
                seg,
                tf * k as f64 / 2000.0,
                &job.robot().q_rest,
            )
            .unwrap();
            v = v.max(qd.fixed_rows::<2>(0).norm());
            a = a.max(qdd.fixed_rows::<2>(0).norm());
        }
        (v, a)
    }

    #[test]
    fn a_straight_platform_move_under_speed_and_acceleration_limits_is_a_trapezoid() {
        // Closed form: a trapezoid lasts d/v + v/a when d ≥ v²/a, else 2√(d/a).
        let (v, a) = (1.0, 3.0);
        let job = job_with(
            MotionLimitsSpec {
                platform_speed_m_s: Some(v),
                platform_acceleration_m_s2: Some(a),
                ..Default::default()
            },
            0.0,
        );
        let mut data = job.robot().create_data();
        for d in [2.0, 0.8, 0.2] {
            let mut seg = straight(&job, d);
            seg.time_law = time_optimal_law(&job, &mut data, &seg, &job.robot().q_rest).unwrap();
            let closed = if d >= v * v / a {
                d / v + v / a
            } else {
                2.0 * (d / a).sqrt()
            };
            let tf = seg.time_law.duration_s();
            assert!(tf >= closed * (1.0 - 1e-9), "d = {d}: {tf} < {closed}");
            assert!(tf <= closed * 1.02, "d = {d}: {tf} vs {closed}");
            let (pv, pa) = peaks(&job, &seg);
            assert!(pv <= v * (1.0 + 1e-6), "d = {d}: speed {pv}");
            assert!(pa <= a * 1.01, "d = {d}: acceleration {pa}");
        }
    }

    #[test]
    fn the_time_optimal_arm_move_keeps_its_torque_limits_and_is_faster_than_the_rule() {
        let free = job_with(MotionLimitsSpec::default(), 20.0);
        let model = free.robot().clone();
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
            time_law: TimeLaw::linear(0.9),
        };
        let limit = [8.0, 12.0, 8.0, 2.0, 2.0, 1.0];
        let job = job_with(
            MotionLimitsSpec {
                joint_torque_n_m: Some(limit.to_vec()),
                joint_velocity_rad_s: Some(vec![3.0; 6]),
                ..Default::default()
            },
            20.0,
        );
        let mut data = model.create_data();
        let mut fast = seg;
        fast.time_law = time_optimal_law(&job, &mut data, &seg, &model.q_rest).unwrap();
        let tf = fast.time_law.duration_s();
        let mut worst = 0.0f64;
        for k in 0..=2000 {
            let (q, qd, qdd) =
                segment_state(&model, &mut data, &fast, tf * k as f64 / 2000.0, &q_to).unwrap();
            let tau = *rnea(&model, &mut data, &q, &qd, &qdd);
            for i in 0..6 {
                worst = worst.max(tau[3 + i].abs() / limit[i]);
                assert!(
                    qd[3 + i].abs() <= 3.0 * (1.0 + 1e-6),
                    "q̇{i} = {}",
                    qd[3 + i]
                );
            }
        }
        assert!(worst <= 1.01, "torque at {worst} of its limit");
        assert!(worst >= 0.9, "some limit binds: {worst}");
        // Uniform scaling of the rule's cubic to the same limits is slower.
        let k = super::super::scaling::min_time_scale(&job, &mut data, &seg, 201, &model.q_rest)
            .unwrap();
        assert!(tf < 0.95 * k * 0.9, "{tf} vs {}", k * 0.9);
    }
    /// The least wheel-edge force along `seg` at `instants + 1` instants uniform in time.
    fn least_edge_force_n(job: &Job, seg: &Segment, instants: usize) -> f64 {
        let model = job.robot().as_ref();
        let mut data = model.create_data();
        let tf = seg.time_law.duration_s();
        (0..=instants)
            .map(|k| {
                let t = tf * k as f64 / instants as f64;
                let (q, qd, qdd) = segment_state(model, &mut data, seg, t, &model.q_rest).unwrap();
                rnea(model, &mut data, &q, &qd, &qdd);
                let edges = edge_normal_forces(model, &data);
                edges.iter().copied().fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_time_optimal_move_bound_by_tipping_keeps_the_margin_between_its_samples_too() {
        // The margin at 60 % of the least edge force at rest: the platform's acceleration,
        // its stated limit far above, is bound by tipping alone.
        let free = job_with(MotionLimitsSpec::default(), 0.0);
        let at_rest = least_edge_force_n(&free, &straight(&free, 0.0), 1);
        let margin = 0.6 * at_rest;
        let job = job_with(
            MotionLimitsSpec {
                platform_speed_m_s: Some(3.0),
                platform_acceleration_m_s2: Some(50.0),
                ..Default::default()
            },
            margin,
        );
        let mut data = job.robot().create_data();
        let mut seg = straight(&job, 2.0);
        seg.time_law = time_optimal_law(&job, &mut data, &seg, &job.robot().q_rest).unwrap();
        let least = least_edge_force_n(&job, &seg, 20_000);
        assert!(least >= margin, "{least} N below the margin {margin} N");
        assert!(
            least <= margin + 0.05 * (at_rest - margin),
            "tipping binds: {least} N against the margin {margin} N"
        );
    }
}
