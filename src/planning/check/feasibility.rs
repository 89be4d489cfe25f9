//! The feasibility pass run on every sample of a plan: joint limits, singularity margin on
//! the task lines, tipping, collisions of the platform and the arm, and straightness of the
//! task lines. Each check reports how far it is violated (thesis 6.2), not only a flag.

use super::continuous::{SegmentCertificate, SegmentSweep, SweepBounds};
use super::kind::{CONTINUITY_FACTOR, CONTINUITY_FLOOR, Check};
use super::report::FeasibilityReport;
use super::tally::Tally;
use crate::collision::CollisionWorld;
use crate::dynamics::{Coords, edge_normal_forces, rnea, tipping_deficit};
use crate::job::{Job, PlannerOptions};
use crate::kinematics::{compute_jacobian, forward_kinematics, min_singular_value};
use crate::math::rotation_log;
use crate::planning::timing::motion_limits::{certify_rates, jerk_excess, state_excess};
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{
    Sample, Segment, SegmentMotion, SegmentSummary, TaskLine, segment_jerk, segment_state,
};
use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;

/// Tolerance below which a tool line deviation is numerical noise [m, rad].
pub const TASK_LINE_TOLERANCE: f64 = 1e-6;

/// The state at which a segment starts, where the plan's stored sample at that instant is the
/// previous segment's end: same configuration and velocity, but the starting segment's own
/// acceleration (and with it its own forces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryStart {
    /// Index of the shared, stored boundary sample.
    pub sample: usize,
    /// The starting segment's state at its local time 0 (`state.segment` is its index).
    pub state: Sample,
}

/// Run every check on every sample, and the joint-limit, tipping and collision checks also on
/// the starting side of every segment boundary, so that both accelerations meeting at a
/// boundary are checked. A violation on the starting side names the starting segment.
/// Then certify every segment's clearance and joint limits between its samples
/// ([`SegmentSweep`]); the per-segment certified clearances are returned beside the report.
///
/// Stretches of samples and the segments' certificates are checked in parallel; their
/// [`Tally`]s are merged in plan order, so the report is that of one pass in plan order.
pub fn check_samples(
    job: &Job,
    samples: &[Sample],
    boundary_starts: &[BoundaryStart],
    segments: &[Segment],
    summaries: &[SegmentSummary],
    world: &CollisionWorld,
) -> (FeasibilityReport, Vec<Option<f64>>) {
    let checks = Checks {
        model: job.robot().as_ref(),
        segments,
        options: job.planner(),
        summaries,
        world,
        sample_count: samples.len(),
    };
    let (mut tally, (certified, clearances)) = rayon::join(
        || checks.check_states(samples, boundary_starts),
        || checks.certify_segments(samples, job.required_clearance_m()),
    );
    tally.merge(certified);
    (
        tally.into_report(
            samples.len() + boundary_starts.len(),
            job.required_clearance_m(),
        ),
        clearances,
    )
}

/// The largest `|q̈|` of each of the nine coordinates (platform x, y, yaw, joints 1..6)
/// over each segment's samples and its boundary start.
fn acceleration_peaks(
    segments: usize,
    samples: &[Sample],
    boundary_starts: &[BoundaryStart],
) -> Vec<[f64; 9]> {
    let mut peaks = vec![[0.0f64; 9]; segments];
    for s in samples
        .iter()
        .chain(boundary_starts.iter().map(|b| &b.state))
    {
        if let Some(p) = peaks.get_mut(s.segment) {
            let accelerations = s.platform_acceleration.iter().chain(s.qdd.iter());
            for (peak, a) in p.iter_mut().zip(accelerations) {
                *peak = peak.max(a.abs());
            }
        }
    }
    peaks
}

/// Coordinate `i` of `[x, y, θ, q_1..q_6]` in words.
fn coordinate_name(i: usize) -> String {
    match i {
        0 => "platform x".to_string(),
        1 => "platform y".to_string(),
        2 => "platform yaw".to_string(),
        j => format!("joint {}", j - 2),
    }
}

/// A jump of an acceleration below this is rounding [rad/s², m/s²].
pub const ACCELERATION_STEP_TOLERANCE: f64 = 1e-6;

/// Samples checked together by one worker: a few hundred µs of work.
const SAMPLES_PER_STRETCH: usize = 32;

/// What the checks read: the robot, the planner's margins, the plan's segments and the world.
#[derive(Clone, Copy)]
struct Checks<'a> {
    model: &'a RobotModel,
    segments: &'a [Segment],
    options: &'a PlannerOptions,
    summaries: &'a [SegmentSummary],
    world: &'a CollisionWorld,
    /// Samples of the whole plan.
    sample_count: usize,
}

impl Checks<'_> {
    /// The checks at the stored `samples` and the `boundary_starts` (sorted by sample), in
    /// stretches of [`SAMPLES_PER_STRETCH`] in parallel, merged in sample order.
    fn check_states(&self, samples: &[Sample], boundary_starts: &[BoundaryStart]) -> Tally {
        let peaks = acceleration_peaks(self.segments.len(), samples, boundary_starts);
        let peaks = &peaks;
        let stretches: Vec<Tally> = samples
            .par_chunks(SAMPLES_PER_STRETCH)
            .enumerate()
            .map_init(
                || self.model.create_data(),
                |data, (c, stretch)| {
                    let first = c * SAMPLES_PER_STRETCH;
                    let from = boundary_starts.partition_point(|b| b.sample < first);
                    let previous = first.checked_sub(1).map(|k| {
                        let at = boundary_starts.partition_point(|b| b.sample < k);
                        let start = boundary_starts.get(at).filter(|b| b.sample == k);
                        (&samples[k], start.map(|b| &b.state))
                    });
                    let starts = &boundary_starts[from..];
                    self.check_stretch(data, first, stretch, starts, previous, peaks)
                },
            )
            .collect();
        let mut tally = Tally::default();
        for stretch in stretches {
            tally.merge(stretch);
        }
        tally
    }

    /// The stored samples `first..first + stretch.len()` and the boundary starts among
    /// `starts` (sorted by sample, none before `first`) that fall on them; `previous` is the
    /// sample before `first` with the boundary start on it, if any (for the continuity of
    /// the interval between them).
    fn check_stretch<'s>(
        &self,
        data: &mut RobotData,
        first: usize,
        stretch: &'s [Sample],
        starts: &'s [BoundaryStart],
        mut previous: Option<(&'s Sample, Option<&'s Sample>)>,
        peaks: &[[f64; 9]],
    ) -> Tally {
        let mut tally = Tally::default();
        let mut starts = starts.iter().peekable();
        for (j, s) in stretch.iter().enumerate() {
            let k = first + j;
            if let Some((before, start)) = previous {
                // An interval that opens a segment starts from that segment's own state.
                let from = match start {
                    Some(b) if b.segment == s.segment => b,
                    _ => before,
                };
                self.check_continuity(&mut tally, k, from, s, peaks);
            }
            self.check_joint_limits(&mut tally, k, s);
            self.check_dynamics(data, &mut tally, k, s);
            self.check_collisions(data, &mut tally, k, s);
            if let SegmentMotion::Line { line, .. } = &self.segments[s.segment].motion {
                self.check_task_line(data, &mut tally, k, s, line);
            }
            if k == 0 || k + 1 == self.sample_count {
                // The robot is at rest before the plan and after it.
                let mut rest = *s;
                rest.platform_acceleration = Vector3::zeros();
                rest.qdd = Vector6::zeros();
                self.check_acceleration_step(&mut tally, k, &rest, s);
            }
            let mut start = None;
            while let Some(b) = starts.next_if(|b| b.sample == k) {
                self.check_acceleration_step(&mut tally, k, s, &b.state);
                self.check_joint_limits(&mut tally, k, &b.state);
                self.check_dynamics(data, &mut tally, k, &b.state);
                self.check_collisions(data, &mut tally, k, &b.state);
                start = Some(&b.state);
            }
            previous = Some((s, start));
        }
        tally
    }

    /// [`Check::Continuity`] over the interval from state `a` to sample `b` (`k`) of one
    /// segment: for each of the nine coordinates, the mean acceleration `|Δq̇| / Δt` against
    /// [`CONTINUITY_FACTOR`] times the larger of `|q̈|` at the two ends, or the largest `|q̈|`
    /// sampled in the segment (`peaks`) where that is more, plus [`CONTINUITY_FLOOR`]. A time
    /// law that leaves or reaches a segment end at high ṡ, or any speed change faster than
    /// the samples show, fails it.
    fn check_continuity(
        &self,
        t: &mut Tally,
        k: usize,
        a: &Sample,
        b: &Sample,
        peaks: &[[f64; 9]],
    ) {
        let dt = b.t_s - a.t_s;
        if a.segment != b.segment || dt.is_nan() || dt <= 0.0 {
            return;
        }
        let coordinates = (0..3)
            .map(|i| {
                (
                    a.platform_velocity[i],
                    b.platform_velocity[i],
                    a.platform_acceleration[i],
                    b.platform_acceleration[i],
                )
            })
            .chain((0..N_JOINTS).map(|i| (a.qd[i], b.qd[i], a.qdd[i], b.qdd[i])));
        let mut worst: Option<(f64, usize, f64, f64)> = None;
        for (i, (va, vb, aa, ab)) in coordinates.enumerate() {
            let mean = (vb - va).abs() / dt;
            let sampled = aa.abs().max(ab.abs());
            let allowed = (CONTINUITY_FACTOR * sampled).max(peaks[b.segment][i]);
            let excess = mean - (allowed + CONTINUITY_FLOOR);
            if excess > 0.0 && worst.is_none_or(|w| excess > w.0) {
                worst = Some((excess, i, mean, sampled));
            }
        }
        if let Some((excess, i, mean, sampled)) = worst {
            let coordinate = coordinate_name(i);
            let detail = format!(
                "{coordinate}: speed changes at {mean:.1} on average over {:.2} ms, the \
                 accelerations at the samples are at most {sampled:.1}",
                dt * 1e3
            );
            self.record(t, Check::Continuity, excess, k, b, detail);
        }
    }

    /// [`Check::AccelerationStep`] where the robot states a jerk limit: the largest jump
    /// between the accelerations of state `a` and state `b` at the same instant (sample `k`).
    fn check_acceleration_step(&self, t: &mut Tally, k: usize, a: &Sample, b: &Sample) {
        if !self.model.limits.jerk_limited() {
            return;
        }
        let accelerations = |s: &Sample| {
            let (p, q) = (s.platform_acceleration, s.qdd);
            [p[0], p[1], p[2], q[0], q[1], q[2], q[3], q[4], q[5]]
        };
        let (aa, ab) = (accelerations(a), accelerations(b));
        let (i, step) = (0..9)
            .map(|i| (i, (ab[i] - aa[i]).abs()))
            .fold((0, 0.0), |w, c| if c.1 > w.1 { c } else { w });
        if step > ACCELERATION_STEP_TOLERANCE {
            let detail = format!(
                "{}: the acceleration jumps from {:.4} to {:.4}",
                coordinate_name(i),
                aa[i],
                ab[i]
            );
            self.record(t, Check::AccelerationStep, step, k, b, detail);
        }
    }

    /// The jerk limits on a task line at local time `t_s` (reported at sample `k`, state
    /// `s`): the line's joints are no polynomial, so its jerk ([`segment_jerk`]) is checked
    /// at the samples and the middles between them.
    fn check_line_jerk(
        &self,
        data: &mut RobotData,
        tally: &mut Tally,
        k: usize,
        s: &Sample,
        t_s: f64,
        q_prev: &Vector6<f64>,
    ) {
        let Ok(jerk) = segment_jerk(self.model, data, &self.segments[s.segment], t_s, q_prev)
        else {
            return;
        };
        let mut found = Vec::new();
        jerk_excess(&self.model.limits, &jerk, |check, amount, detail| {
            found.push((check, amount, detail()))
        });
        for (check, amount, detail) in found {
            self.record(tally, check, amount, k, s, detail);
        }
    }

    /// [`Check::AccelerationStep`] at the knots of a speed profile, whose path acceleration
    /// steps there: the accelerations just before and just after each knot.
    fn check_profile_steps(
        &self,
        data: &mut RobotData,
        tally: &mut Tally,
        samples: &[Sample],
        k: usize,
    ) {
        let segment = &self.segments[k];
        let [first, last] = self.summaries[k].samples;
        let tf = segment.time_law.duration_s();
        let eps = 1e-9 * tf;
        let mut q_prev = samples[first].q;
        for t in segment.time_law.knot_times().step_by(2) {
            if t <= 0.0 || t >= tf {
                continue;
            }
            let states = [t - eps, t + eps]
                .map(|t| segment_state(self.model, data, segment, t, &q_prev).ok());
            let [Some(before), Some(after)] = states else {
                continue;
            };
            q_prev = after.0.fixed_rows::<6>(3).into_owned();
            let i = (first + ((t / tf) * (last - first) as f64).floor() as usize).min(last);
            let as_sample = |(_, _, qdd): (Coords, Coords, Coords)| {
                let mut s = samples[i];
                s.segment = k;
                s.t_s = samples[first].t_s + t;
                s.platform_acceleration = qdd.fixed_rows::<3>(0).into_owned();
                s.qdd = qdd.fixed_rows::<6>(3).into_owned();
                s
            };
            self.check_acceleration_step(tally, i, &as_sample(before), &as_sample(after));
        }
    }

    fn record(
        &self,
        t: &mut Tally,
        check: Check,
        amount: f64,
        k: usize,
        s: &Sample,
        detail: String,
    ) {
        t.record(self.summaries, check, amount, k, s, detail);
    }

    /// Joint limits of Table B.3, naming the joint furthest beyond its limit.
    fn check_joint_limits(&self, t: &mut Tally, k: usize, s: &Sample) {
        let model = self.model;
        let excess = model.limit_excess(&s.q);
        if excess > 0.0 {
            let joint = (0..N_JOINTS)
                .max_by(|&a, &b| {
                    let e = |i: usize| (model.q_lower[i] - s.q[i]).max(s.q[i] - model.q_upper[i]);
                    e(a).total_cmp(&e(b))
                })
                .unwrap_or(0);
            let detail = format!("joint {}", joint + 1);
            self.record(t, Check::JointLimits, excess, k, s, detail);
        }
    }

    /// Wheel normal forces from the Newton–Euler model against the tipping margin
    /// (Appendix A), and the robot's velocity, acceleration and torque limits.
    fn check_dynamics(&self, data: &mut RobotData, t: &mut Tally, k: usize, s: &Sample) {
        let mut q = Coords::zeros();
        let mut qd = Coords::zeros();
        let mut qdd = Coords::zeros();
        q.fixed_rows_mut::<3>(0).copy_from(&s.platform);
        q.fixed_rows_mut::<6>(3).copy_from(&s.q);
        qd.fixed_rows_mut::<3>(0).copy_from(&s.platform_velocity);
        qd.fixed_rows_mut::<6>(3).copy_from(&s.qd);
        qdd.fixed_rows_mut::<3>(0)
            .copy_from(&s.platform_acceleration);
        qdd.fixed_rows_mut::<6>(3).copy_from(&s.qdd);
        let tau = *rnea(self.model, data, &q, &qd, &qdd);
        self.check_motion_limits(t, k, s, &tau);
        let edges = edge_normal_forces(self.model, data);
        t.min_edge = edges.iter().cloned().fold(t.min_edge, f64::min);
        let deficit = tipping_deficit(&edges, self.options.tipping_margin_n());
        if deficit > 0.0 {
            let detail = format!("edge forces {edges:.1?} N");
            self.record(t, Check::Tipping, deficit, k, s, detail);
        }
    }

    /// The robot's motion limits at a state whose generalized forces are `tau`.
    fn check_motion_limits(&self, t: &mut Tally, k: usize, s: &Sample, tau: &Coords) {
        let limits = self.model.limits;
        if !limits.any() {
            return;
        }
        let tau_arm = tau.fixed_rows::<6>(3).into_owned();
        let mut found = Vec::new();
        state_excess(
            &limits,
            &s.platform_velocity,
            &s.platform_acceleration,
            &s.qd,
            &tau_arm,
            |check, amount, detail| found.push((check, amount, detail())),
        );
        for (check, amount, detail) in found {
            self.record(t, check, amount, k, s, detail);
        }
    }

    /// Platform and arm against the walls, the obstacles and the floor; leaves the forward
    /// kinematics of the sample in `self.data`.
    fn check_collisions(&self, data: &mut RobotData, t: &mut Tally, k: usize, s: &Sample) {
        forward_kinematics(self.model, data, &s.platform, &s.q);
        let pp = self
            .world
            .platform_penetration(self.model, &data.world_from_platform);
        if pp.depth_m > 0.0 {
            self.record(
                t,
                Check::PlatformCollision,
                pp.depth_m,
                k,
                s,
                self.hit_in_words(pp.hit),
            );
        }
        let ap = self.world.arm_penetration(self.model, data);
        if ap.depth_m > 0.0 {
            self.record(
                t,
                Check::ArmCollision,
                ap.depth_m,
                k,
                s,
                self.hit_in_words(ap.hit),
            );
        }
    }

    /// Which part met which object, in words (`link3 in wall y_max`).
    fn hit_in_words(&self, hit: Option<crate::collision::Hit>) -> String {
        hit.map_or_else(String::new, |h| h.describe(self.model))
    }

    /// On a task line: the singularity margin, and the tool's distance from the straight
    /// segment and orientation error in frame 0 (4.1)–(4.2). Needs the forward kinematics of
    /// the sample in `self.data`.
    fn check_task_line(
        &self,
        data: &mut RobotData,
        tally: &mut Tally,
        k: usize,
        s: &Sample,
        line: &TaskLine,
    ) {
        compute_jacobian(self.model, data);
        let sigma = min_singular_value(&data.jacobian);
        tally.min_sigma = tally.min_sigma.min(sigma);
        let margin = self.options.singularity_margin();
        if sigma < margin {
            let detail = format!("σ_min = {sigma:.4}");
            self.record(tally, Check::Singularity, margin - sigma, k, s, detail);
        }
        let tool = data.base_from_frame[6];
        let a = line.base_from_start.translation.vector;
        let ab = line.end_in_base - a;
        let t = ((tool.translation.vector - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        let dist = (tool.translation.vector - (a + ab * t)).norm();
        let rot = rotation_log(&(line.base_from_start.rotation.inverse() * tool.rotation)).norm();
        tally.max_dev = tally.max_dev.max(dist);
        if dist > TASK_LINE_TOLERANCE || rot > TASK_LINE_TOLERANCE {
            let detail = format!("{dist:.2e} m, {rot:.2e} rad");
            self.record(tally, Check::TaskLine, dist.max(rot), k, s, detail);
        }
    }

    /// Certify each segment over continuous time, in parallel; a shortfall below
    /// `required_m` is a [`Check::Clearance`] violation, a joint beyond its limits between
    /// samples a [`Check::JointLimits`] one. Returns the segments' tally in segment order and
    /// each segment's certified clearance (`None` where the motion cannot be evaluated between
    /// samples, which the sample checks report).
    fn certify_segments(&self, samples: &[Sample], required_m: f64) -> (Tally, Vec<Option<f64>>) {
        let (model, world, segments) = (self.model, self.world, self.segments);
        let bounds = SweepBounds::new(model);
        let certified: Vec<(Tally, Option<f64>)> = segments
            .par_iter()
            .zip(self.summaries.par_iter())
            .enumerate()
            .map_init(
                || (model.create_data(), Vec::new()),
                |(data, states), (k, (segment, summary))| {
                    let [first, last] = summary.samples;
                    let n = last - first;
                    let tf = segment.time_law.duration_s();
                    states.clear();
                    states.extend((first..=last).map(|i| {
                        let local = if i == last {
                            tf
                        } else {
                            tf * (i - first) as f64 / n as f64
                        };
                        let s = &samples[i];
                        (segment.time_law.eval(local).0, s.platform, s.q)
                    }));
                    let segment_bounds = match &segment.motion {
                        SegmentMotion::Platform { q, .. } => bounds.with_arm_at(model, data, q),
                        _ => bounds,
                    };
                    let sweep = SegmentSweep {
                        model,
                        world,
                        bounds: &segment_bounds,
                        segment,
                        required_m,
                    };
                    let certificate = sweep.certify(states);
                    let mut tally = Tally::default();
                    self.certify_limits_between(data, &mut tally, samples, k);
                    let clearance = certificate.ok().map(|cert| {
                        self.record_certificate(&mut tally, samples, states, k, &cert, required_m);
                        cert.min_clearance_m
                    });
                    (tally, clearance)
                },
            )
            .collect();
        let mut tally = Tally::default();
        let mut clearances = Vec::with_capacity(certified.len());
        for (segment_tally, clearance) in certified {
            tally.merge(segment_tally);
            clearances.push(clearance);
        }
        (tally, clearances)
    }

    /// Record segment `k`'s certificate `cert` over its path parameters `states` (the
    /// segment's samples).
    fn record_certificate(
        &self,
        t: &mut Tally,
        samples: &[Sample],
        states: &[(f64, Vector3<f64>, Vector6<f64>)],
        k: usize,
        cert: &SegmentCertificate,
        required: f64,
    ) {
        let first = self.summaries[k].samples[0];
        // Violations name this segment at the sample where its interval starts.
        let at = |s_local: f64| {
            let i = states.iter().rposition(|x| x.0 <= s_local).unwrap_or(0);
            let mut state = samples[first + i];
            state.segment = k;
            (first + i, state)
        };
        if cert.uncertified_intervals > 0 {
            let (i, state) = at(0.0);
            let detail = format!(
                "{} sample intervals without a motion bound (σ_min too small)",
                cert.uncertified_intervals
            );
            self.record(
                t,
                Check::Clearance,
                required.max(f64::MIN_POSITIVE),
                i,
                &state,
                detail,
            );
        }
        if cert.min_clearance_m < required {
            let (i, state) = at(cert.nearest_at_s);
            let detail = cert.nearest.map_or_else(
                || format!("certified clearance {:.4} m", cert.min_clearance_m),
                |h| {
                    format!(
                        "{}: certified clearance {:.4} m",
                        h.describe(self.model),
                        cert.min_clearance_m
                    )
                },
            );
            self.record(
                t,
                Check::Clearance,
                required - cert.min_clearance_m,
                i,
                &state,
                detail,
            );
        }
        if cert.limit_excess_rad > 0.0 {
            let (i, state) = at(0.0);
            let detail = format!("joint {} between samples", cert.limit_joint + 1);
            self.record(
                t,
                Check::JointLimits,
                cert.limit_excess_rad,
                i,
                &state,
                detail,
            );
        }
        t.min_clearance = t.min_clearance.min(cert.min_clearance_m);
    }

    /// The motion limits between the samples of segment `k`: certified for the
    /// kinematic limits of platform and arm moves ([`certify_rates`]); torques, and every
    /// limit on task lines, checked at the middle of each sample interval (and, for a speed
    /// profile, at its knots and the middles between them).
    fn certify_limits_between(
        &self,
        data: &mut RobotData,
        tally: &mut Tally,
        samples: &[Sample],
        k: usize,
    ) {
        let segment = &self.segments[k];
        let [first, last] = self.summaries[k].samples;
        let limits = self.model.limits;
        if !limits.any() || last <= first {
            return;
        }
        let tf = segment.time_law.duration_s();
        let n = (last - first) as f64;
        let mut found = Vec::new();
        for (i, sample) in samples.iter().enumerate().take(last).skip(first) {
            let (t_a, t_b) = (tf * (i - first) as f64 / n, tf * (i + 1 - first) as f64 / n);
            found.clear();
            certify_rates(&limits, segment, t_a, t_b, &mut found);
            let mut state = *sample;
            state.segment = k;
            for (check, amount, detail) in found.drain(..) {
                self.record(tally, check, amount, i, &state, detail);
            }
            // The middle of the interval, for the torques and the task lines.
            let Ok((q, qd, qdd)) =
                segment_state(self.model, data, segment, 0.5 * (t_a + t_b), &sample.q)
            else {
                continue;
            };
            let tau = *rnea(self.model, data, &q, &qd, &qdd);
            let mut mid = state;
            mid.platform_velocity = qd.fixed_rows::<3>(0).into_owned();
            mid.platform_acceleration = qdd.fixed_rows::<3>(0).into_owned();
            mid.qd = qd.fixed_rows::<6>(3).into_owned();
            mid.t_s = state.t_s + 0.5 * (t_b - t_a);
            self.check_motion_limits(tally, i, &mid, &tau);
            if limits.jerk_limited() && matches!(segment.motion, SegmentMotion::Line { .. }) {
                self.check_line_jerk(data, tally, i, &state, t_a, &sample.q);
                self.check_line_jerk(data, tally, i, &mid, 0.5 * (t_a + t_b), &sample.q);
                if i + 1 == last {
                    let mut end = samples[last];
                    end.segment = k;
                    self.check_line_jerk(data, tally, last, &end, tf, &sample.q);
                }
            }
        }
        if limits.jerk_limited() {
            self.check_profile_steps(data, tally, samples, k);
        }
        // A speed profile also at its knots and the middles between them.
        let mut q_prev = samples[first].q;
        for t in segment.time_law.knot_times() {
            let i = (first + ((t / tf) * n).floor() as usize).min(last);
            let Ok((q, qd, qdd)) = segment_state(self.model, data, segment, t, &q_prev) else {
                continue;
            };
            q_prev = q.fixed_rows::<6>(3).into_owned();
            let tau = *rnea(self.model, data, &q, &qd, &qdd);
            let mut state = samples[i];
            state.segment = k;
            state.platform_velocity = qd.fixed_rows::<3>(0).into_owned();
            state.platform_acceleration = qdd.fixed_rows::<3>(0).into_owned();
            state.qd = qd.fixed_rows::<6>(3).into_owned();
            state.t_s = samples[first].t_s + t;
            self.check_motion_limits(tally, i, &state, &tau);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::PlannerKind;
    use crate::planning::assemble_plan;
    use crate::planning::check::report::Violation;
    use crate::trajectory::SegmentKind;
    use crate::trajectory::{QuarticPath, TimeLaw, platform_move_duration_s};
    use nalgebra::Vector3;

    fn case1_with_samples(n: usize) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["samples_per_segment"] = n.into();
        Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
    }

    fn platform_move(
        model: &RobotModel,
        from: Vector3<f64>,
        to: Vector3<f64>,
        law: TimeLaw,
    ) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(from, to, Vector3::zeros()),
                q: model.q_rest,
            },
            time_law: law,
        }
    }

    #[test]
    fn a_segment_whose_start_acceleration_tips_the_robot_is_infeasible_and_named() {
        // Segment 1 starts with b3 = −1/tf² (4.25): ṡ(0) = 2/tf, so its acceleration at
        // t = 0 is q''(0)·ṡ² = 6Δ·4/tf² = 24Δ/tf² = 18 m/s² for Δ = 0.5 m, tf = √(2/3) s —
        // beyond tipping (Table A.4: 12.7 m/s²) — while ṡ → 0 at its end and its stored
        // samples (from t = tf/10 on, at most ≈ 7.7 m/s²) stay below. The shared boundary sample stores segment 0's
        // end, a rest-to-rest cubic braking at a_max = 3 m/s².
        let job = case1_with_samples(11);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let (a, b, c) = (
            Vector3::new(-0.5, 1.5, 0.0),
            Vector3::new(0.0, 1.5, 0.0),
            Vector3::new(0.5, 1.5, 0.0),
        );
        let segments = [
            platform_move(
                model,
                a,
                b,
                TimeLaw::linear(platform_move_duration_s(model, &a, &b, 3.0)),
            ),
            platform_move(model, b, c, TimeLaw::new((2.0f64 / 3.0).sqrt(), -1.0)),
        ];
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &segments, &world).unwrap();
        assert!((plan.samples[10].platform_acceleration.x + 3.0).abs() < 1e-9);
        // The premise: the stored samples alone pass the tipping check.
        let (stored_only, _) =
            check_samples(&job, &plan.samples, &[], &segments, &plan.segments, &world);
        assert!(
            stored_only
                .violations
                .iter()
                .all(|v| v.check != Check::Tipping),
            "{}",
            stored_only.describe()
        );
        assert!(!plan.feasible);
        let tipping = plan
            .feasibility
            .violations
            .iter()
            .find(|v| v.check == Check::Tipping)
            .expect("the start of segment 1 tips");
        assert_eq!((tipping.segment, tipping.sample), (1, 10), "{tipping:?}");
        assert!(tipping.amount > 0.0);
        assert!(
            plan.feasibility.describe().contains("segments[1]"),
            "{}",
            plan.feasibility.describe()
        );
        assert_eq!(plan.feasibility.samples_checked, plan.samples.len() + 1);
    }

    #[test]
    fn the_stretches_checked_apart_give_the_tally_of_one_pass_over_all_samples() {
        // Three hard platform moves of 41 samples each: tipping is violated over several
        // stretches, with a boundary start between each pair of segments.
        let mut doc: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!(
                "{}/examples/thesis-case1.json",
                env!("CARGO_MANIFEST_DIR")
            ))
            .unwrap(),
        )
        .unwrap();
        doc["planner"]["samples_per_segment"] = 41.into();
        doc["planner"]["tipping_margin_n"] = 150.0.into();
        let job = Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap();
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let poses = [
            Vector3::new(-0.5, 1.5, 0.0),
            Vector3::new(0.3, 1.5, 0.0),
            Vector3::new(0.3, 2.2, 0.5),
            Vector3::new(-0.4, 2.0, 0.0),
        ];
        let segments: Vec<Segment> = poses
            .windows(2)
            .map(|w| {
                let tf = platform_move_duration_s(model, &w[0], &w[1], 3.0);
                platform_move(model, w[0], w[1], TimeLaw::new(0.8 * tf, -0.5 / tf.powi(2)))
            })
            .collect();
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &segments, &world).unwrap();
        assert!(plan.samples.len() > 3 * SAMPLES_PER_STRETCH);
        let boundary_starts: Vec<BoundaryStart> = plan.segments[1..]
            .iter()
            .enumerate()
            .map(|(j, summary)| BoundaryStart {
                sample: summary.samples[0],
                state: Sample {
                    segment: j + 1,
                    ..plan.samples[summary.samples[0]]
                },
            })
            .collect();
        let checks = Checks {
            model,
            segments: &segments,
            options: job.planner(),
            summaries: &plan.segments,
            world: &world,
            sample_count: plan.samples.len(),
        };
        let split = checks.check_states(&plan.samples, &boundary_starts);
        let mut data = model.create_data();
        let peaks = acceleration_peaks(segments.len(), &plan.samples, &boundary_starts);
        let whole =
            checks.check_stretch(&mut data, 0, &plan.samples, &boundary_starts, None, &peaks);
        let tipping = whole.clone().into_report(0, 0.0);
        let v = tipping
            .violations
            .iter()
            .find(|v| v.check == Check::Tipping)
            .expect("the premise: the moves tip");
        assert!(v.samples_violating > SAMPLES_PER_STRETCH, "{v:?}");
        assert_eq!(split, whole);
    }

    /// Thesis case 1 on the built-in robot stating the realistic limits with jerk limits.
    fn case1_with_jerk_limits() -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let robot = crate::robot::RobotSpec {
            limits: crate::robot::realistic_jerk_limits(),
            ..crate::robot::RobotSpec::vincitech()
        };
        doc["robot"] = serde_json::to_value(robot).unwrap();
        Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap()
    }

    fn worst(plan: &crate::planning::Plan, check: Check) -> Option<&Violation> {
        plan.feasibility
            .violations
            .iter()
            .find(|v| v.check == check)
    }

    #[test]
    fn under_jerk_limits_a_quadratic_law_steps_its_acceleration_and_the_smooth_law_does_not() {
        let job = case1_with_jerk_limits();
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let (a, b) = (Vector3::new(-0.5, 1.5, 0.0), Vector3::new(0.1, 1.6, 0.2));
        // Slow enough for every limit: 0.6 m in 6 s.
        let linear = platform_move(model, a, b, TimeLaw::linear(6.0));
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[linear], &world).unwrap();
        let step = worst(&plan, Check::AccelerationStep).expect("the linear law steps");
        // q̈ = q''(0) ṡ² = 6 Δx / T² at the start: 0.1 m/s² along x.
        assert!((step.amount - 0.1).abs() < 1e-9, "{step:?}");
        assert!(step.detail.contains("platform x"), "{}", step.detail);
        let smooth = platform_move(model, a, b, TimeLaw::smooth(6.0, 0.3));
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[smooth], &world).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
    }

    #[test]
    fn a_move_too_quick_for_the_jerk_limit_is_refused_between_its_samples() {
        // The smooth law at f = 0 on the cubic path is x = d c(c(τ)), c = 3τ² − 2τ³, whose
        // jerk peaks at 58.5 d / T³ (τ = ½): 10.4 m/s³ for 0.6 m in 1.5 s, 5.4 over the limit.
        let job = case1_with_jerk_limits();
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let (a, b) = (Vector3::new(-0.5, 1.5, 0.0), Vector3::new(0.1, 1.5, 0.0));
        let quick = platform_move(model, a, b, TimeLaw::smooth(1.5, 0.0));
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[quick], &world).unwrap();
        let jerk = worst(&plan, Check::PlatformJerk).expect("over the 5 m/s³ limit");
        let exact = 58.5 * 0.6 / 1.5f64.powi(3) - 5.0;
        assert!(
            jerk.amount >= exact - 1e-9 && jerk.amount < exact + 0.05,
            "{jerk:?}"
        );
        // Twice as long: 1.3 m/s³, within the limit.
        let slow = platform_move(model, a, b, TimeLaw::smooth(3.0, 0.0));
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[slow], &world).unwrap();
        assert!(worst(&plan, Check::PlatformJerk).is_none());
        assert!(worst(&plan, Check::AccelerationStep).is_none());
    }

    /// A rest-to-rest platform move of `d` m along x whose law has squared path speed `x` at
    /// the profile's grid points.
    fn platform_move_with_profile(model: &RobotModel, d: f64, x: impl Fn(usize) -> f64) -> Segment {
        use crate::trajectory::{PROFILE_INTERVALS, SpeedProfile};
        let profile =
            SpeedProfile::new(std::array::from_fn::<f64, { PROFILE_INTERVALS + 1 }, _>(x));
        platform_move(
            model,
            Vector3::new(-0.5, 1.5, 0.0),
            Vector3::new(-0.5 + d, 1.5, 0.0),
            TimeLaw::profile(profile.unwrap()),
        )
    }

    #[test]
    fn a_law_that_leaves_its_start_at_high_speed_between_samples_fails_continuity() {
        // ṡ² = 0.25 /s² everywhere (a 2 s move), but 400 times that at the next five knots:
        // the platform leaves its start at 20 times the path speed and covers the first 5 %
        // of its path in 10 ms, all between the first two of its 101 samples.
        let job = case1_with_samples(101);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let steady = platform_move_with_profile(model, 0.6, |_| 0.25);
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[steady], &world).unwrap();
        assert!(
            plan.feasibility
                .violations
                .iter()
                .all(|v| v.check != Check::Continuity),
            "{}",
            plan.feasibility.describe()
        );
        let jump =
            platform_move_with_profile(
                model,
                0.6,
                |i| if (1..=5).contains(&i) { 100.0 } else { 0.25 },
            );
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[jump], &world).unwrap();
        assert!(!plan.feasible);
        let v = plan
            .feasibility
            .violations
            .iter()
            .find(|v| v.check == Check::Continuity)
            .expect("the jump is caught");
        assert_eq!((v.segment, v.sample), (0, 1), "{v:?}");
        assert!(v.amount > 1.0, "{v:?}");
        assert!(v.detail.starts_with("platform x"), "{}", v.detail);
        let text = plan.feasibility.describe();
        assert!(
            text.contains("continuity of the speeds violated by"),
            "{text}"
        );
        assert!(text.contains("platform move"), "{text}");
    }

    #[test]
    fn the_benchmark_plans_keep_their_speeds_continuous_between_samples() {
        for n in [1, 2, 4] {
            let job = crate::planning::test_jobs::case(n);
            let plan = crate::planning::plan_benchmark(&job).unwrap();
            assert!(
                plan.feasibility
                    .violations
                    .iter()
                    .all(|v| v.check != Check::Continuity),
                "case {n}: {}",
                plan.feasibility.describe()
            );
        }
    }

    #[test]
    fn a_collision_is_described_in_words() {
        // The platform driven through the wall y_min (at y = −1 m).
        let job = case1_with_samples(11);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let (a, b) = (Vector3::new(0.0, 1.5, 0.0), Vector3::new(0.0, -1.3, 0.0));
        let law = TimeLaw::linear(platform_move_duration_s(model, &a, &b, 3.0));
        let plan = assemble_plan(
            &job,
            PlannerKind::Benchmark,
            &[platform_move(model, a, b, law)],
            &world,
        )
        .unwrap();
        let text = plan.feasibility.describe();
        assert!(text.contains("platform collision violated by"), "{text}");
        assert!(text.contains("platform in wall y_min"), "{text}");
        assert!(
            !text.contains("Some(") && !text.contains("PlatformMove"),
            "{text}"
        );
    }
}
