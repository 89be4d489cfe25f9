//! The five segments of a task (4.4.1): platform move, arm to the task start, task in, task
//! out, arm back to rest — each a path with a time law — and their sampling and energy.

use super::kind::SegmentKind;
use super::{LineTable, QuarticPath, Sample, TaskLine, TaskLineError, TimeLaw};
use crate::dynamics::{
    Coords, Energy, EnergyAccumulator, PowerTerms, ScaledEnergy, arm_power, integrate_power,
    platform_power, power_terms, rnea,
};
use crate::kinematics::forward_kinematics;
use crate::math::zyz_from_rotation;
use crate::robot::{RobotData, RobotModel};
use nalgebra::{Vector3, Vector6};

/// What moves during a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentMotion {
    /// The platform follows a quartic path in `[x, y, θ]` (4.9)–(4.12); the arm holds `q`.
    Platform {
        path: QuarticPath<3>,
        q: Vector6<f64>,
    },
    /// The arm follows a joint-space quartic (4.20); the platform stands at `platform`.
    Arm {
        platform: Vector3<f64>,
        path: QuarticPath<6>,
    },
    /// The tool runs along the task line (4.21), inwards (`outward == false`: start → task)
    /// or back out; the line fraction is the rest-to-rest cubic `3s² − 2s³` of s.
    Line { line: TaskLine, outward: bool },
}

/// A segment: its task, kind, motion and time law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub task: usize,
    pub kind: SegmentKind,
    pub motion: SegmentMotion,
    pub time_law: TimeLaw,
}

/// Generalized state `(q, q̇, q̈)` of the segment at local time `t_s`; `q_prev` is the arm
/// configuration of the previous sample (used for branch continuity on task lines).
pub fn segment_state(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    t_s: f64,
    q_prev: &Vector6<f64>,
) -> Result<(Coords, Coords, Coords), TaskLineError> {
    segment_state_with(model, data, segment, t_s, q_prev, None)
}

/// [`segment_state`], a task line's joints from `table` (its tabulated joint path, see
/// [`LineTable`]) instead of inverse kinematics where one is given. With a table `data`
/// is left as it was.
pub fn segment_state_with(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    t_s: f64,
    q_prev: &Vector6<f64>,
    table: Option<&LineTable>,
) -> Result<(Coords, Coords, Coords), TaskLineError> {
    let (s, sd, sdd) = segment.time_law.eval(t_s);
    let mut q = Coords::zeros();
    let mut qd = Coords::zeros();
    let mut qdd = Coords::zeros();
    match &segment.motion {
        SegmentMotion::Platform { path, q: arm } => {
            let (p, v, a) = path.eval_time(s, sd, sdd);
            q.fixed_rows_mut::<3>(0).copy_from(&p);
            qd.fixed_rows_mut::<3>(0).copy_from(&v);
            qdd.fixed_rows_mut::<3>(0).copy_from(&a);
            q.fixed_rows_mut::<6>(3).copy_from(arm);
        }
        SegmentMotion::Arm { platform, path } => {
            let (p, v, a) = path.eval_time(s, sd, sdd);
            q.fixed_rows_mut::<3>(0).copy_from(platform);
            q.fixed_rows_mut::<6>(3).copy_from(&p);
            qd.fixed_rows_mut::<6>(3).copy_from(&v);
            qdd.fixed_rows_mut::<6>(3).copy_from(&a);
        }
        SegmentMotion::Line { line, outward } => {
            // σ(s) = 3s² − 2s³ inwards, 1 − σ(s) outwards.
            let sigma = 3.0 * s * s - 2.0 * s * s * s;
            let dsig = 6.0 * s - 6.0 * s * s;
            let ddsig = 6.0 - 12.0 * s;
            let (sig, sig_d, sig_dd) = (sigma, dsig * sd, ddsig * sd * sd + dsig * sdd);
            let (sig, sig_d, sig_dd) = if *outward {
                (1.0 - sig, -sig_d, -sig_dd)
            } else {
                (sig, sig_d, sig_dd)
            };
            let m = match table {
                Some(table) => table.joint_state(sig, sig_d, sig_dd),
                None => line.joint_state(model, data, sig, sig_d, sig_dd, q_prev)?,
            };
            let (qa, qda, qdda) = (m.q, m.qd, m.qdd);
            q.fixed_rows_mut::<3>(0).copy_from(&line.platform);
            q.fixed_rows_mut::<6>(3).copy_from(&qa);
            qd.fixed_rows_mut::<6>(3).copy_from(&qda);
            qdd.fixed_rows_mut::<6>(3).copy_from(&qdda);
        }
    }
    Ok((q, qd, qdd))
}

fn arm_q(q: &Coords) -> Vector6<f64> {
    Vector6::from_fn(|i, _| q[3 + i])
}

/// Where a segment starts within the plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentStart {
    /// Plan time at the segment start [s].
    pub t0_s: f64,
    /// Index of the segment in the plan.
    pub index: usize,
    /// Arm configuration just before the segment (branch continuity on task lines) [rad].
    pub q_hint: Vector6<f64>,
}

/// The state of a segment at one of its samples, as handed to a [`walk_segment`] visitor.
pub struct SampleState<'a> {
    /// Index of the sample in the segment, `0..n`.
    pub k: usize,
    /// Local time [s].
    pub t_s: f64,
    pub q: &'a Coords,
    pub qd: &'a Coords,
    pub qdd: &'a Coords,
    /// Power terms at the sample (4.34), (4.36), (4.39).
    pub terms: &'a PowerTerms,
}

/// Walk `n ≥ 2` instants uniformly in time over the segment (one Newton–Euler pass each) and
/// return its energy ([`segment_energy`]). `visit` is called at each sample right after its
/// inverse dynamics, so `data` holds that sample's forces. The energy is that of the
/// continuous motion, whatever `n` is: the reported plan energy and the optimizer's cost
/// both come from it.
pub fn walk_segment(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
    visit: impl FnMut(&mut RobotData, &SampleState<'_>),
) -> Result<Energy, TaskLineError> {
    walk_segment_with(model, data, segment, n, q_hint, None, visit)
}

/// [`walk_segment`] with a task line's joints from its tabulated joint path where `table`
/// is given ([`segment_state_with`]).
pub fn walk_segment_with(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
    table: Option<&LineTable>,
    mut visit: impl FnMut(&mut RobotData, &SampleState<'_>),
) -> Result<Energy, TaskLineError> {
    walk_samples(model, data, segment, n, q_hint, table, |data, s| {
        visit(data, s);
    })?;
    segment_energy_with(model, data, segment, q_hint, table)
}

/// The `n` uniform samples of the segment, each handed to `visit` after its inverse
/// dynamics.
fn walk_samples(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
    table: Option<&LineTable>,
    mut visit: impl FnMut(&mut RobotData, &SampleState<'_>),
) -> Result<(), TaskLineError> {
    let tf = segment.time_law.duration_s();
    let dt = tf / (n - 1) as f64;
    let mut q_prev = *q_hint;
    for k in 0..n {
        let t = dt * k as f64;
        let (q, qd, qdd) = segment_state_with(model, data, segment, t, &q_prev, table)?;
        let tau = *rnea(model, data, &q, &qd, &qdd);
        let terms = power_terms(&tau, &qd);
        visit(
            data,
            &SampleState {
                k,
                t_s: t,
                q: &q,
                qd: &qd,
                qdd: &qdd,
                terms: &terms,
            },
        );
        q_prev = arm_q(&q);
    }
    Ok(())
}

/// Equal parts into which a segment under the quadratic time law (smooth over its whole
/// duration) is first split for [`integrate_power`]; a speed profile's intervals, between
/// whose knots s̈ jumps, are its pieces.
const QUADRATIC_LAW_SPLITS: usize = 8;

/// The energy of the segment's continuous motion, `∫ Σ|p_i| dt` (4.32)–(4.42), by adaptive
/// quadrature to [`crate::dynamics::ENERGY_RELATIVE_TOLERANCE`] ([`integrate_power`]),
/// the smooth pieces being the whole segment under the quadratic law and the intervals of a
/// speed profile. Independent of any sampling of the segment; allocation-free (the
/// optimizer's hot path).
pub fn segment_energy(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    q_hint: &Vector6<f64>,
) -> Result<Energy, TaskLineError> {
    segment_energy_with(model, data, segment, q_hint, None)
}

/// [`segment_energy`] with a task line's joints from its tabulated joint path where `table`
/// is given.
pub fn segment_energy_with(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    q_hint: &Vector6<f64>,
    table: Option<&LineTable>,
) -> Result<Energy, TaskLineError> {
    let law = &segment.time_law;
    let power = |t: f64, q_prev: &Vector6<f64>| {
        let (q, qd, qdd) = segment_state_with(model, data, segment, t, q_prev, table)?;
        let tau = *rnea(model, data, &q, &qd, &qdd);
        Ok((power_terms(&tau, &qd), arm_q(&q)))
    };
    let (breaks, splits) = quadrature_pieces(law);
    integrate_power(breaks, splits, *q_hint, power)
}

/// The breaks between which a time law's motion is smooth, and the parts each piece is
/// first split into: a speed profile's knots, or the whole duration of the quadratic law in
/// [`QUADRATIC_LAW_SPLITS`] parts.
fn quadrature_pieces(law: &TimeLaw) -> (impl Iterator<Item = f64> + '_, usize) {
    let quadratic = !law.is_profile();
    let whole = quadratic.then_some([0.0, law.duration_s()]);
    let breaks = law
        .knot_times()
        .step_by(2)
        .chain(whole.into_iter().flatten());
    (breaks, if quadratic { QUADRATIC_LAW_SPLITS } else { 1 })
}

/// The segment's energy for every uniform slow-down `k ≥ k_min` of its time law
/// ([`ScaledEnergy`]: from the static and dynamic parts of its power, one pass); `None`
/// where wheel friction, whose force scales with the speed and not its square, makes the
/// scaling inexact.
pub fn segment_scaled_energy(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    q_hint: &Vector6<f64>,
    k_min: f64,
) -> Result<Option<ScaledEnergy>, TaskLineError> {
    if model.wheel_friction != 0.0 {
        return Ok(None);
    }
    let law = &segment.time_law;
    let zero = Coords::zeros();
    let parts = |t: f64, q_prev: &Vector6<f64>| {
        let (q, qd, qdd) = segment_state_with(model, data, segment, t, q_prev, None)?;
        let tau = *rnea(model, data, &q, &qd, &qdd);
        let gravity = *rnea(model, data, &q, &zero, &zero);
        let a = power_terms(&gravity, &qd);
        let b = power_terms(&(tau - gravity), &qd);
        Ok((a, b, arm_q(&q)))
    };
    let (breaks, splits) = quadrature_pieces(law);
    Ok(Some(ScaledEnergy::tabulate(
        breaks, splits, *q_hint, k_min, parts,
    )?))
}

/// An estimate of the segment's energy from `n ≥ 2` uniform samples of its power
/// ([`EnergyAccumulator`]: the cubic through neighbouring samples, integrated in absolute
/// value). Cheaper than [`segment_energy`] at small `n` and exact for power terms that are
/// cubic in time, but blind to what happens between samples: for estimates only (stage 1's
/// cost of a candidate stop), never for a reported energy.
pub fn segment_energy_estimate(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
) -> Result<Energy, TaskLineError> {
    let mut acc = EnergyAccumulator::new();
    walk_samples(model, data, segment, n, q_hint, None, |_, s| {
        acc.push(s.t_s, s.terms)
    })?;
    Ok(acc.finish())
}

/// Sample `n ≥ 2` instants uniformly in time, appending to `out`; returns the segment's
/// energy ([`walk_segment`]).
pub fn sample_segment(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    start: &SegmentStart,
    out: &mut Vec<Sample>,
) -> Result<Energy, TaskLineError> {
    let (t0_s, index) = (start.t0_s, start.index);
    walk_segment(model, data, segment, n, &start.q_hint, |data, s| {
        let qa = arm_q(s.q);
        forward_kinematics(model, data, &s.q.fixed_rows::<3>(0).into_owned(), &qa);
        let tool = data.world_from_frame[6];
        out.push(Sample {
            t_s: t0_s + s.t_s,
            platform: s.q.fixed_rows::<3>(0).into_owned(),
            platform_velocity: s.qd.fixed_rows::<3>(0).into_owned(),
            platform_acceleration: s.qdd.fixed_rows::<3>(0).into_owned(),
            q: qa,
            qd: arm_q(s.qd),
            qdd: arm_q(s.qdd),
            tool_position_m: tool.translation.vector,
            tool_zyz_rad: zyz_from_rotation(tool.rotation.matrix()),
            power_arm_w: arm_power(s.terms),
            power_platform_w: platform_power(s.terms),
            segment: index,
        });
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::platform_move_duration_s;
    use approx::assert_relative_eq;

    fn cubic_platform_move(model: &RobotModel, from: Vector3<f64>, to: Vector3<f64>) -> Segment {
        let tf = platform_move_duration_s(model, &from, &to, 3.0);
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(from, to, Vector3::zeros()),
                q: model.q_rest,
            },
            time_law: TimeLaw::linear(tf),
        }
    }

    #[test]
    fn a_2_m_platform_move_draws_81_joules() {
        // p5 = 0 with the linear time law is the rest-to-rest cubic; tf = √(6d/a_max) = 2 s
        // (4.29); E = m v_peak² = 0.375 · 36 kg · 3 m/s² · 2 m = 81 J (NOTES, derived figures).
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let seg = cubic_platform_move(
            &model,
            Vector3::new(1.0, 1.0, 0.4),
            Vector3::new(2.2, 2.6, 0.4),
        );
        assert_relative_eq!(seg.time_law.duration_s(), 2.0, epsilon = 1e-12);
        let e = segment_energy(&model, &mut data, &seg, &model.q_rest).unwrap();
        assert!(
            (e.platform_j - 81.0).abs() <= 1e-6 * 81.0,
            "{} J",
            e.platform_j
        );
        assert!(e.arm_j.abs() < 1e-9);
    }

    #[test]
    fn a_benchmark_platform_move_draws_the_closed_form_energy() {
        // The same closed form on a benchmark move, stored or not: E = 0.375 m a d.
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let (from, to) = (
            Vector3::new(-2.25, 3.0, 1.0),
            Vector3::new(-1.595, 4.0, 1.0),
        );
        let seg = cubic_platform_move(&model, from, to);
        let e = segment_energy(&model, &mut data, &seg, &model.q_rest).unwrap();
        let d = (to - from).norm();
        assert_relative_eq!(e.platform_j, 0.375 * 36.0 * 3.0 * d, max_relative = 1e-9);
        let mut out = Vec::new();
        let start = SegmentStart {
            t0_s: 0.0,
            index: 0,
            q_hint: model.q_rest,
        };
        let e2 = sample_segment(&model, &mut data, &seg, 100, &start, &mut out).unwrap();
        assert_eq!(e, e2);
        assert_eq!(out.len(), 100);
        assert_relative_eq!(out[99].platform, to, epsilon = 1e-12);
    }
}
