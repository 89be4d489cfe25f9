//! The plan's motion at a controller's rate: samples every `1/R` s from the start to the
//! plan's duration, the last one exactly at the end, each evaluated from the continuous
//! motion ([`MotionSegment`]) — not interpolated between the stored samples.
//!
//! The segment of plan time `t` is the last one starting at or before `t`: consecutive
//! segments share their end instant, which belongs to the later one except at the very end
//! of the plan. A sample holds the state `(q, q̇, q̈)` of (4.10), (4.21), the tool pose by
//! forward kinematics (3.6)–(3.9) and the power (4.35), (4.37), (4.41) from Newton–Euler
//! inverse dynamics, as the stored samples do.
//!
//! On a task line the joints follow by inverse kinematics on the line's branch, the 2π
//! representative of each angle continuous with the previous configuration: that of the
//! previous sample in the segment, or, for the segment's first sample, the configuration at
//! the end of the segment before it (as the planner sampled it). When consecutive sample
//! instants are further apart than `1/LINE_CARRY_STEPS` of the line's duration, the
//! configuration is carried through intermediate instants, so that a low rate cannot lose
//! the branch.

use crate::dynamics::{arm_power, platform_power, power_terms, rnea};
use crate::kinematics::forward_kinematics;
use crate::math::zyz_from_rotation;
use crate::planning::plan::Plan;
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{
    MotionFormError, MotionSegment, Sample, Segment, SegmentKind, SegmentMotion, TaskLineError,
    segment_state,
};
use nalgebra::Vector6;

/// Lowest rate [Hz].
pub const MIN_RATE_HZ: f64 = 1.0;
/// Highest rate [Hz].
pub const MAX_RATE_HZ: f64 = 1000.0;
/// Most samples one evaluation may produce (memory bound of a download: about 0.3 kB per
/// sample in memory and 0.6 kB in JSON).
pub const MAX_RATE_SAMPLES: usize = 500_000;
/// Finest subdivision of a task line through which its configuration is carried between
/// two sample instants.
pub const LINE_CARRY_STEPS: usize = 64;

/// A sampling rate within `[MIN_RATE_HZ, MAX_RATE_HZ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleRate(f64);

/// Why the motion cannot be evaluated at a rate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RateError {
    #[error("must be a number from 1 to 1000 Hz, got {rate_hz}")]
    OutOfRange { rate_hz: f64 },
    #[error(
        "at {rate_hz} Hz the plan's {duration_s:.3} s would take {samples} samples, more than \
         the {MAX_RATE_SAMPLES} one trajectory may hold"
    )]
    TooManySamples {
        rate_hz: f64,
        duration_s: f64,
        samples: usize,
    },
    #[error("the plan holds no continuous motion (it was stored before the motion was kept)")]
    NoMotion,
    #[error(transparent)]
    Form(#[from] MotionFormError),
    #[error("segments[{segment}] ({kind:?} of tasks[{task}]) at {t_s} s: {source}")]
    Segment {
        segment: usize,
        task: usize,
        kind: SegmentKind,
        t_s: f64,
        source: TaskLineError,
    },
}

impl SampleRate {
    /// `rate_hz` when it lies in `[MIN_RATE_HZ, MAX_RATE_HZ]`.
    pub fn new(rate_hz: f64) -> Result<Self, RateError> {
        if (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz) {
            Ok(SampleRate(rate_hz))
        } else {
            Err(RateError::OutOfRange { rate_hz })
        }
    }

    /// The rate [Hz].
    pub fn hz(self) -> f64 {
        self.0
    }

    /// Number of instants over `duration_s`: `k / R` for every k with `k / R < duration_s`,
    /// and `duration_s` itself (counted exactly up to 10¹² instants, beyond as at least that).
    pub fn instant_count(self, duration_s: f64) -> usize {
        let estimate = duration_s * self.0;
        if estimate >= 1e12 {
            return 1e12 as usize;
        }
        // k/R < duration for k < ceil(duration · R), checked against rounding, plus the end.
        let mut n = estimate.ceil().max(0.0) as usize;
        while n > 0 && self.grid_s(n - 1) >= duration_s {
            n -= 1;
        }
        while self.grid_s(n) < duration_s {
            n += 1;
        }
        n + 1
    }

    fn grid_s(self, k: usize) -> f64 {
        k as f64 / self.0
    }
}

/// The motion of `plan` at `rate` for the robot `model` it was planned for.
pub fn sample_at_rate(
    model: &RobotModel,
    plan: &Plan,
    rate: SampleRate,
) -> Result<Vec<Sample>, RateError> {
    if plan.motion.is_empty() {
        return Err(RateError::NoMotion);
    }
    let segments = plan
        .motion
        .iter()
        .enumerate()
        .map(|(k, form)| form.segment(k))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(k) = (1..plan.motion.len()).find(|&k| {
        let (before, form) = (&plan.motion[k - 1], &plan.motion[k]);
        form.start_s < before.start_s
    }) {
        return Err(RateError::Form(MotionFormError::Invalid {
            segment: k,
            field: "start_s",
            rule: "must not precede the start of the segment before".into(),
        }));
    }
    sample_segments_at_rate(model, &plan.motion, &segments, rate)
}

/// `plan` with its samples at `rate` ([`sample_at_rate`]); each segment's `samples` range
/// becomes `[first, last]` of the rate samples spanning it (the last at or before its start,
/// the first at or after its end). Energies, path lengths and the feasibility report stay
/// those of the planner's own samples.
pub fn plan_at_rate(model: &RobotModel, plan: &Plan, rate: SampleRate) -> Result<Plan, RateError> {
    let samples = sample_at_rate(model, plan, rate)?;
    let mut at_rate = plan.without_samples();
    let last = samples.len() - 1;
    for summary in &mut at_rate.segments {
        let end_s = summary.start_s + summary.duration_s;
        let first = samples.partition_point(|s| s.t_s <= summary.start_s).max(1) - 1;
        let past = samples.partition_point(|s| s.t_s < end_s).min(last);
        summary.samples = [first, past.max(first)];
    }
    at_rate.samples = samples;
    Ok(at_rate)
}

/// The motion of `segments` (their continuous form `motion`, for the start times) at `rate`.
pub fn sample_segments_at_rate(
    model: &RobotModel,
    motion: &[MotionSegment],
    segments: &[Segment],
    rate: SampleRate,
) -> Result<Vec<Sample>, RateError> {
    let (Some(last), true) = (motion.last(), motion.len() == segments.len()) else {
        return Err(RateError::NoMotion);
    };
    let duration_s = last.start_s + last.duration_s;
    let n = rate.instant_count(duration_s);
    if !(n <= MAX_RATE_SAMPLES && duration_s.is_finite()) {
        return Err(RateError::TooManySamples {
            rate_hz: rate.hz(),
            duration_s,
            samples: n,
        });
    }
    let mut out = Vec::with_capacity(n);
    let instants = (0..n).map(|k| {
        if k + 1 == n {
            duration_s
        } else {
            rate.grid_s(k)
        }
    });
    sample_at_instants(model, motion, segments, instants, &mut out)?;
    Ok(out)
}

/// The motion of `segments` (their continuous form `motion`, for the start times) at the
/// plan times `instants` (non-decreasing, within the plan), appended to `out`.
pub fn sample_at_instants(
    model: &RobotModel,
    motion: &[MotionSegment],
    segments: &[Segment],
    instants: impl IntoIterator<Item = f64>,
    out: &mut Vec<Sample>,
) -> Result<(), RateError> {
    if motion.is_empty() || motion.len() != segments.len() {
        return Err(RateError::NoMotion);
    }
    let mut data = model.create_data();
    let mut carry = Carry {
        segment: 0,
        t_s: 0.0,
        q: model.q_rest,
    };
    for t_s in instants {
        let index = motion
            .partition_point(|m| m.start_s <= t_s)
            .clamp(1, motion.len())
            - 1;
        let local_s = (t_s - motion[index].start_s).clamp(0.0, motion[index].duration_s);
        let fail = |t: f64, source| RateError::Segment {
            segment: index,
            task: segments[index].task,
            kind: segments[index].kind,
            t_s: t,
            source,
        };
        while carry.segment < index {
            let seg = &segments[carry.segment];
            let tf = seg.time_law.duration_s();
            let q_end =
                carry
                    .arm_at(model, &mut data, seg, tf)
                    .map_err(|e| RateError::Segment {
                        segment: carry.segment,
                        task: seg.task,
                        kind: seg.kind,
                        t_s: motion[carry.segment].start_s + tf,
                        source: e,
                    })?;
            carry = Carry {
                segment: carry.segment + 1,
                t_s: 0.0,
                q: q_end,
            };
        }
        let seg = &segments[index];
        let q_prev = carry
            .prev_for(model, &mut data, seg, local_s)
            .map_err(|e| fail(t_s, e))?;
        let (q, qd, qdd) =
            segment_state(model, &mut data, seg, local_s, &q_prev).map_err(|e| fail(t_s, e))?;
        let tau = *rnea(model, &mut data, &q, &qd, &qdd);
        let terms = power_terms(&tau, &qd);
        let platform = q.fixed_rows::<3>(0).into_owned();
        let qa = arm(&q);
        forward_kinematics(model, &mut data, &platform, &qa);
        let tool = data.world_from_frame[6];
        out.push(Sample {
            t_s,
            platform,
            platform_velocity: qd.fixed_rows::<3>(0).into_owned(),
            platform_acceleration: qdd.fixed_rows::<3>(0).into_owned(),
            q: qa,
            qd: arm(&qd),
            qdd: arm(&qdd),
            tool_position_m: tool.translation.vector,
            tool_zyz_rad: zyz_from_rotation(tool.rotation.matrix()),
            power_arm_w: arm_power(&terms),
            power_platform_w: platform_power(&terms),
            segment: index,
        });
        carry = Carry {
            segment: index,
            t_s: local_s,
            q: qa,
        };
    }
    Ok(())
}

fn arm(q: &crate::dynamics::Coords) -> Vector6<f64> {
    q.fixed_rows::<N_JOINTS>(3).into_owned()
}

/// The arm configuration `q` known at local time `t_s` of segment `segment`.
struct Carry {
    segment: usize,
    t_s: f64,
    q: Vector6<f64>,
}

impl Carry {
    /// The configuration to continue from at local time `t_s` of `seg` (the carried
    /// segment): on a task line, carried through intermediate instants at most
    /// `1/LINE_CARRY_STEPS` of its duration apart.
    fn prev_for(
        &self,
        model: &RobotModel,
        data: &mut RobotData,
        seg: &Segment,
        t_s: f64,
    ) -> Result<Vector6<f64>, TaskLineError> {
        if !matches!(seg.motion, SegmentMotion::Line { .. }) {
            return Ok(self.q);
        }
        let step_s = seg.time_law.duration_s() / LINE_CARRY_STEPS as f64;
        let (mut t, mut q) = (self.t_s, self.q);
        while t_s - t > step_s {
            t += step_s;
            q = arm(&segment_state(model, data, seg, t, &q)?.0);
        }
        Ok(q)
    }

    /// The arm configuration at local time `t_s` of `seg` (the carried segment).
    fn arm_at(
        &self,
        model: &RobotModel,
        data: &mut RobotData,
        seg: &Segment,
        t_s: f64,
    ) -> Result<Vector6<f64>, TaskLineError> {
        let q_prev = self.prev_for(model, data, seg, t_s)?;
        Ok(arm(&segment_state(model, data, seg, t_s, &q_prev)?.0))
    }
}

#[cfg(test)]
#[path = "rate_tests.rs"]
mod tests;
