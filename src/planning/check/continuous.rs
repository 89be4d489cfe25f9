//! Certificates over continuous time: the clearance and the joint limits of a segment hold
//! between its samples, not only at them.
//!
//! Between two samples at path coordinates `s_a < s_b` every point of the robot stays within
//! a distance `D` of where it was at either end, so the robot's distance from the world is at
//! least `max(d_a − D_a, d_b − D_b)` over the whole interval (`d` the distances at the
//! samples). `D` is bounded from the coordinates' excursions over the interval:
//!
//! * a point carried by revolute joint j moves at most `r_j |Δq_j|` when q_j changes by
//!   Δq_j, with `r_j` the distance bound of [`SweepBounds`]; a platform translation moves
//!   every point by |Δxy|, a turn by `R_p |Δθ|`; by the triangle inequality the
//!   contributions add;
//! * on platform and arm moves the coordinates are polynomials in s (4.12), (4.20), whose
//!   range over the interval is enclosed by their Bernstein coefficients
//!   ([`QuarticPath::range_on`]), which also bounds the joints against their limits;
//! * on a task line the joints follow `q' = J⁻¹ [ℓ; 0]` (4.21) with ℓ the line vector, so
//!   the joint path's length e over a line fraction Δλ satisfies `de/dλ ≤ |ℓ| / σ_min(J)`, and
//!   σ_min(J) falls at most `L_J e` from its value σ_a at the sample (Weyl's inequality with
//!   the Lipschitz constant `L_J` of J). Integrating `(σ_a − L_J e) de ≤ |ℓ| dλ` gives
//!   `e ≤ (σ_a − √(σ_a² − 2 L_J |ℓ| Δλ)) / L_J` whenever the root is real. Tighter, from
//!   the joint rate g_a = ‖q'‖ = ‖J⁻¹ [ℓ; 0]‖ at the sample itself: differentiating
//!   `J q' = [ℓ; 0]` gives `‖q''‖ ≤ L_J g² / σ_min(J)`, so `dg/de ≤ L_J g / (σ_a − L_J e)`,
//!   `g ≤ g_a σ_a / (σ_a − L_J e)`, and the same integral holds with |ℓ| replaced by
//!   `g_a σ_a` (≤ |ℓ|, since ‖J⁻¹ x‖ ≤ ‖x‖ / σ_min).
//!
//! Where the bound does not certify the required clearance (or the limits), the interval is
//! halved at a configuration computed from the segment's closed-form motion, down to
//! [`MAX_REFINEMENTS`] levels.

use crate::collision::{Clearance, CollisionWorld, Hit};
use crate::kinematics::{compute_jacobian, forward_kinematics, min_singular_value};
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{Segment, SegmentMotion, TaskLineError};
use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;

/// Deepest halving of one sample interval.
pub const MAX_REFINEMENTS: u32 = 10;

/// Sample intervals certified together by one worker: a few hundred µs of work.
const INTERVALS_PER_PIECE: usize = 16;

/// How far below the nearest sample of a segment the certified clearance may be left without
/// refining [m].
pub const TIGHTNESS_M: f64 = 0.001;

/// Distances are queried up to this far [m]; a certified clearance above it is reported as
/// this value.
pub const CLEARANCE_REPORT_CAP_M: f64 = 0.5;

/// The robot model's constants for bounding motion between two configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepBounds {
    /// Bound on the distance of any point moved by joint j from joint j's axis [m]: the DH
    /// offsets `|d_i| + |a_i|` from joint j to the tool plus the thickest link's radius.
    pub joint_lever_m: [f64; N_JOINTS],
    /// Bound on the horizontal distance of any point of the robot from the platform's
    /// vertical axis [m].
    pub platform_lever_m: f64,
    /// Lipschitz constant of the geometric Jacobian in the spectral norm per unit
    /// `‖Δq‖₂`: with `R_i` the tool's distance bound from joint i,
    /// `‖∂J/∂q_k‖²_F ≤ Σ_{i>k} (4R_i² + 1) + (k + 1) R_k²`, and `L_J² = Σ_k ‖∂J/∂q_k‖²_F`.
    pub jacobian_lipschitz: f64,
}

impl SweepBounds {
    pub fn new(model: &RobotModel) -> Self {
        let radius = model.links.iter().map(|l| l.radius_m).fold(0.0, f64::max);
        let mut reach = [0.0; N_JOINTS];
        let mut acc = 0.0;
        for j in (0..N_JOINTS).rev() {
            acc += model.dh[j].d_m.abs() + model.dh[j].a_m.abs();
            reach[j] = acc;
        }
        let joint_lever_m = reach.map(|r| r + radius);
        let p = &model.platform;
        let base = p.arm_base_in_platform.xy().norm();
        let platform_lever_m = p.half_x_m.hypot(p.half_y_m).max(base + joint_lever_m[0]);
        let mut l2 = 0.0;
        for k in 0..N_JOINTS {
            let distal: f64 = (k + 1..N_JOINTS)
                .map(|i| 4.0 * reach[i] * reach[i] + 1.0)
                .sum();
            l2 += distal + (k + 1) as f64 * reach[k] * reach[k];
        }
        SweepBounds {
            joint_lever_m,
            platform_lever_m,
            jacobian_lipschitz: l2.sqrt(),
        }
    }

    /// Displacement bound [m] of any robot point for joint excursions `dq` [rad] and platform
    /// excursions `dxy` [m], `dtheta` [rad].
    pub fn displacement_m(&self, dq: &Vector6<f64>, dxy: f64, dtheta: f64) -> f64 {
        let arm: f64 = (0..N_JOINTS).map(|j| self.joint_lever_m[j] * dq[j]).sum();
        arm + dxy + self.platform_lever_m * dtheta
    }

    /// The same bounds with the platform lever of the robot holding the arm at `q`: the
    /// largest horizontal distance of the footprint's corners and of the link capsules
    /// (endpoints plus radius: a segment's farthest point from an axis is an end) from the
    /// platform's vertical axis. Tighter than [`Self::platform_lever_m`] for a tucked arm.
    pub fn with_arm_at(&self, model: &RobotModel, data: &mut RobotData, q: &Vector6<f64>) -> Self {
        forward_kinematics(model, data, &Vector3::zeros(), q);
        let p = &model.platform;
        let lever = model
            .links
            .iter()
            .flat_map(|l| {
                let pose = data.world_from_frame[l.body];
                [pose * l.start_in_body, pose * l.end_in_body]
                    .map(|x| x.coords.xy().norm() + l.radius_m)
            })
            .fold(p.half_x_m.hypot(p.half_y_m), f64::max);
        SweepBounds {
            platform_lever_m: lever,
            ..*self
        }
    }

    /// `‖r‖₂`: displacement bound per unit joint-path length ‖Δq‖₂ [m/rad].
    pub fn joint_lever_norm_m(&self) -> f64 {
        self.joint_lever_m.iter().map(|r| r * r).sum::<f64>().sqrt()
    }

    /// Bound on the joint-path length over a task-line fraction `dlambda` of a line of
    /// length `line_m` starting where σ_min(J) = `sigma`; `None` when no bound follows.
    /// With `line_m` = g σ_min(J) (g the joint rate per unit line fraction there) the bound
    /// is the tighter one of the module documentation.
    pub fn line_joint_path_bound(&self, sigma: f64, line_m: f64, dlambda: f64) -> Option<f64> {
        let l = self.jacobian_lipschitz;
        let disc = sigma * sigma - 2.0 * l * line_m * dlambda;
        (sigma > 0.0 && disc >= 0.0).then(|| (sigma - disc.sqrt()) / l)
    }
}

/// What is certified about one segment over continuous time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentCertificate {
    /// Certified lower bound of the robot–world distance over the segment [m] (capped at
    /// [`CLEARANCE_REPORT_CAP_M`]).
    pub min_clearance_m: f64,
    /// The nearest pair where that bound is attained, and the plan-time of the interval's
    /// start [s] (relative to the segment start).
    pub nearest: Option<Hit>,
    pub nearest_at_s: f64,
    /// Largest certified excess of a joint beyond its limits between samples [rad] (0 when
    /// within), and the joint.
    pub limit_excess_rad: f64,
    pub limit_joint: usize,
    /// Intervals where no displacement bound follows even after [`MAX_REFINEMENTS`] halvings
    /// (a task line within reach of a singularity): their clearance is not certified.
    pub uncertified_intervals: usize,
}

impl SegmentCertificate {
    /// The certificate of no interval: the report cap, no excess.
    fn clear() -> Self {
        Self {
            min_clearance_m: CLEARANCE_REPORT_CAP_M,
            nearest: None,
            nearest_at_s: 0.0,
            limit_excess_rad: 0.0,
            limit_joint: 0,
            uncertified_intervals: 0,
        }
    }

    /// Fold in the certificate of the intervals that follow this one's, as one pass over
    /// both would: a bound or an excess replaces the one held only when strictly beyond it,
    /// so the earliest interval attaining either is the one reported.
    fn absorb(&mut self, later: &SegmentCertificate) {
        if later.limit_excess_rad > self.limit_excess_rad {
            self.limit_excess_rad = later.limit_excess_rad;
            self.limit_joint = later.limit_joint;
        }
        if later.min_clearance_m < self.min_clearance_m {
            self.min_clearance_m = later.min_clearance_m;
            self.nearest = later.nearest;
            self.nearest_at_s = later.nearest_at_s;
        }
        self.uncertified_intervals += later.uncertified_intervals;
    }
}

/// One end of an interval: path coordinate, configuration and what was measured there.
#[derive(Debug, Clone, Copy)]
struct End {
    s: f64,
    platform: Vector3<f64>,
    q: Vector6<f64>,
    /// Distance of the platform and the arm from the world, and of the arm from its own
    /// platform (which only the joints change).
    world: Clearance,
    own: Clearance,
    /// σ_min(J) and `g σ_min(J)` with g = ‖J⁻¹ [ℓ; 0]‖ the joint rate per unit line
    /// fraction (at most |ℓ|) [m] (task lines only).
    sigma: f64,
    rate_sigma_m: f64,
}

impl End {
    fn clearance(&self) -> Clearance {
        self.world.min(self.own)
    }
}

/// The segment being certified and what it needs.
pub struct SegmentSweep<'a> {
    pub model: &'a RobotModel,
    pub world: &'a CollisionWorld,
    pub bounds: &'a SweepBounds,
    pub segment: &'a Segment,
    /// Required clearance [m].
    pub required_m: f64,
}

impl SegmentSweep<'_> {
    /// Certify the segment over its samples at path coordinates `s` with configurations
    /// `(platform, q)`; `None` when the motion cannot be evaluated between them (a task line
    /// losing its branch, which the feasibility pass reports at the samples).
    ///
    /// The samples' distances are measured in parallel, then the intervals in pieces of
    /// [`INTERVALS_PER_PIECE`] in parallel, each into a certificate of its own, merged in
    /// interval order ([`SegmentCertificate::absorb`]): the certificate of one pass over the
    /// intervals, and its first error.
    pub fn certify(
        &self,
        samples: &[(f64, Vector3<f64>, Vector6<f64>)],
    ) -> Result<SegmentCertificate, TaskLineError> {
        let ends: Vec<End> = samples
            .par_iter()
            .map_init(
                || self.model.create_data(),
                |data, &(s, platform, q)| self.end(data, s, platform, q),
            )
            .collect();
        let floor_m = refinement_floor_m(&ends);
        let intervals = ends.len().saturating_sub(1);
        let pieces: Vec<Result<SegmentCertificate, TaskLineError>> = (0..intervals
            .div_ceil(INTERVALS_PER_PIECE))
            .into_par_iter()
            .map_init(
                || self.model.create_data(),
                |data, piece| {
                    let first = piece * INTERVALS_PER_PIECE;
                    let last = (first + INTERVALS_PER_PIECE).min(intervals);
                    let mut cert = SegmentCertificate::clear();
                    for i in first..last {
                        self.interval(data, &ends[i], &ends[i + 1], 0, floor_m, &mut cert)?;
                    }
                    Ok(cert)
                },
            )
            .collect();
        let mut cert = SegmentCertificate::clear();
        for piece in pieces {
            cert.absorb(&piece?);
        }
        Ok(cert)
    }

    fn end(&self, data: &mut RobotData, s: f64, platform: Vector3<f64>, q: Vector6<f64>) -> End {
        forward_kinematics(self.model, data, &platform, &q);
        let (world, own) = self
            .world
            .robot_clearances(self.model, data, CLEARANCE_REPORT_CAP_M);
        let (sigma, rate_sigma_m) = match &self.segment.motion {
            SegmentMotion::Line { line, .. } => {
                compute_jacobian(self.model, data);
                let sigma = min_singular_value(&data.jacobian);
                let d = line.displacement_in_base();
                let v = Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0);
                let rate = data
                    .jacobian
                    .lu()
                    .solve(&v)
                    .map_or(f64::INFINITY, |x| x.norm());
                // Rounding of the solve is covered by a relative allowance far above it.
                (sigma, (rate * sigma * (1.0 + 1e-9)).min(d.norm()))
            }
            _ => (f64::INFINITY, 0.0),
        };
        End {
            s,
            platform,
            q,
            world,
            own,
            sigma,
            rate_sigma_m,
        }
    }

    /// Line fraction of the tool at path coordinate s (see `segment_state`).
    fn line_fraction(s: f64, outward: bool) -> f64 {
        let sigma = 3.0 * s * s - 2.0 * s * s * s;
        if outward { 1.0 - sigma } else { sigma }
    }

    /// The configuration at path coordinate `s`, continuing from `near`.
    fn config_at(
        &self,
        data: &mut RobotData,
        s: f64,
        near: &End,
    ) -> Result<(Vector3<f64>, Vector6<f64>), TaskLineError> {
        Ok(match &self.segment.motion {
            SegmentMotion::Platform { path, q } => (path.eval(s).0, *q),
            SegmentMotion::Arm { platform, path } => (*platform, path.eval(s).0),
            SegmentMotion::Line { line, outward } => {
                let lambda = Self::line_fraction(s, *outward);
                let m = line.joint_state(self.model, data, lambda, 0.0, 0.0, &near.q)?;
                (line.platform, m.q)
            }
        })
    }

    /// Displacement bounds from each end over the interval, and the certified joint-limit
    /// excess; `None` where no bound follows (a task line too close to a singularity for
    /// the interval's length).
    fn sweep(&self, a: &End, b: &End) -> (Option<(f64, f64)>, f64, usize) {
        let model = self.model;
        let excess_of = |lo: &Vector6<f64>, hi: &Vector6<f64>| {
            (0..N_JOINTS)
                .map(|j| ((model.q_lower[j] - lo[j]).max(hi[j] - model.q_upper[j]), j))
                .fold((0.0f64, 0usize), |m, x| if x.0 > m.0 { x } else { m })
        };
        match &self.segment.motion {
            SegmentMotion::Platform { path, .. } => {
                let (lo, hi) = path.range_on(a.s, b.s);
                let from = |e: &End| {
                    let ex = (hi - e.platform).sup(&(e.platform - lo));
                    self.bounds
                        .displacement_m(&Vector6::zeros(), ex.x.hypot(ex.y), ex.z)
                };
                (Some((from(a), from(b))), 0.0, 0)
            }
            SegmentMotion::Arm { path, .. } => {
                let (lo, hi) = path.range_on(a.s, b.s);
                let from = |e: &End| {
                    let ex = (hi - e.q).sup(&(e.q - lo));
                    self.bounds.displacement_m(&ex, 0.0, 0.0)
                };
                let (excess, joint) = excess_of(&lo, &hi);
                (Some((from(a), from(b))), excess, joint)
            }
            SegmentMotion::Line { outward, .. } => {
                let dlambda =
                    (Self::line_fraction(b.s, *outward) - Self::line_fraction(a.s, *outward)).abs();
                let ea = self
                    .bounds
                    .line_joint_path_bound(a.sigma, a.rate_sigma_m, dlambda);
                let eb = self
                    .bounds
                    .line_joint_path_bound(b.sigma, b.rate_sigma_m, dlambda);
                let (Some(ea), Some(eb)) = (ea, eb) else {
                    return (None, 0.0, 0);
                };
                let lo = (a.q - Vector6::repeat(ea)).sup(&(b.q - Vector6::repeat(eb)));
                let hi = (a.q + Vector6::repeat(ea)).inf(&(b.q + Vector6::repeat(eb)));
                let (excess, joint) = excess_of(&lo, &hi);
                let r = self.bounds.joint_lever_norm_m();
                (Some((r * ea, r * eb)), excess, joint)
            }
        }
    }

    /// Certify the interval `[a.s, b.s]`, halving it where the bound falls short.
    fn interval(
        &self,
        data: &mut RobotData,
        a: &End,
        b: &End,
        depth: u32,
        floor_m: f64,
        cert: &mut SegmentCertificate,
    ) -> Result<(), TaskLineError> {
        let (sweep, excess, joint) = self.sweep(a, b);
        // The platform's own motion leaves the arm's distance from it unchanged.
        let own_moves = !matches!(self.segment.motion, SegmentMotion::Platform { .. });
        let bound = sweep.map(|(da, db)| {
            let world = (a.world.distance_m - da).max(b.world.distance_m - db);
            let (oa, ob) = if own_moves { (da, db) } else { (0.0, 0.0) };
            let own = (a.own.distance_m - oa).max(b.own.distance_m - ob);
            world.min(own)
        });
        // Refined where the bound does not certify the requirement although the samples keep
        // it, and where it falls more than [`TIGHTNESS_M`] below the nearest sample of the
        // segment and below the interval's own samples (so that the reported clearance is
        // within that of the truth).
        let (ca, cb) = (a.clearance(), b.clearance());
        let at_samples = ca.distance_m.min(cb.distance_m);
        let short = bound.is_none_or(|d| {
            (d < self.required_m && at_samples >= self.required_m)
                || (d < floor_m && d < at_samples - TIGHTNESS_M)
        });
        let over_limit =
            excess > 0.0 && model_within(self.model, &a.q) && model_within(self.model, &b.q);
        if (short || over_limit) && depth < MAX_REFINEMENTS {
            let s = 0.5 * (a.s + b.s);
            let (platform, q) = self.config_at(data, s, a)?;
            let m = self.end(data, s, platform, q);
            self.interval(data, a, &m, depth + 1, floor_m, cert)?;
            return self.interval(data, &m, b, depth + 1, floor_m, cert);
        }
        if excess > cert.limit_excess_rad {
            cert.limit_excess_rad = excess;
            cert.limit_joint = joint;
        }
        let Some(bound) = bound.map(|d| d.min(at_samples)) else {
            cert.uncertified_intervals += 1;
            return Ok(());
        };
        if bound < cert.min_clearance_m {
            cert.min_clearance_m = bound;
            let nearer = if ca.distance_m <= cb.distance_m {
                ca
            } else {
                cb
            };
            cert.nearest = nearer.hit;
            cert.nearest_at_s = a.s;
        }
        Ok(())
    }
}

/// The clearance below which an interval is refined where its bound falls further than
/// [`TIGHTNESS_M`] below its own samples: that much below the nearest sample of the segment.
fn refinement_floor_m(ends: &[End]) -> f64 {
    ends.iter()
        .map(|e| e.clearance().distance_m)
        .fold(f64::INFINITY, f64::min)
        - TIGHTNESS_M
}

/// Whether `q` is within the joint limits.
fn model_within(model: &RobotModel, q: &Vector6<f64>) -> bool {
    model.limit_excess(q) <= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::{Job, JobLimits, PlannerKind};
    use crate::planning::{Check, assemble_plan};
    use crate::trajectory::{QuarticPath, SegmentKind, TimeLaw};
    use std::f64::consts::FRAC_PI_2;

    fn case1(clearance_m: f64, samples: usize) -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        let mut doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        doc["planner"]["clearance_m"] = clearance_m.into();
        doc["planner"]["samples_per_segment"] = samples.into();
        Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap()
    }

    /// A quarter turn in place near the x = 3 wall: the footprint's corner reaches furthest
    /// towards the wall at θ = atan(0.45 / 0.35) ≈ 52°, between the samples at 45° and 90°
    /// of a three-sample walk.
    fn turn(model: &RobotModel, x_m: f64) -> Segment {
        Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::new(
                    Vector3::new(x_m, 2.0, 0.0),
                    Vector3::new(x_m, 2.0, FRAC_PI_2),
                    Vector3::zeros(),
                ),
                q: model.q_rest,
            },
            time_law: TimeLaw::linear(2.0),
        }
    }

    /// The robot's distance from the world at `n` path coordinates of `segment`, densely.
    fn dense_min(job: &Job, segment: &Segment, n: usize) -> f64 {
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let mut data = model.create_data();
        let SegmentMotion::Platform { path, q } = &segment.motion else {
            unreachable!()
        };
        (0..=n)
            .map(|k| {
                let p = path.eval(k as f64 / n as f64).0;
                forward_kinematics(model, &mut data, &p, q);
                world.robot_clearance(model, &data, 1.0).distance_m
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_turn_clear_at_its_samples_but_not_between_them_is_certified_at_its_true_distance() {
        let job = case1(0.02, 101);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let bounds = SweepBounds::new(model);
        let segment = turn(model, 3.0 - 0.58);
        let mut data = model.create_data();
        let at = |s: f64| {
            let SegmentMotion::Platform { path, q } = &segment.motion else {
                unreachable!()
            };
            (s, path.eval(s).0, *q)
        };
        let samples = [at(0.0), at(0.5), at(1.0)];
        let at_samples = samples
            .iter()
            .map(|&(_, p, q)| {
                forward_kinematics(model, &mut data, &p, &q);
                world.robot_clearance(model, &data, 1.0).distance_m
            })
            .fold(f64::INFINITY, f64::min);
        let truth = dense_min(&job, &segment, 20_000);
        assert!(at_samples > truth + 0.003, "{at_samples} vs {truth}");
        let sweep = SegmentSweep {
            model,
            world: &world,
            bounds: &bounds,
            segment: &segment,
            required_m: truth + 0.002,
        };
        let cert = sweep.certify(&samples).unwrap();
        assert!(cert.min_clearance_m <= truth + 1e-9, "{cert:?} vs {truth}");
        assert!(cert.min_clearance_m > truth - 0.002, "{cert:?} vs {truth}");
        // Well clear of the requirement, the bound needs no refinement below it.
        let relaxed = SegmentSweep {
            required_m: truth - 0.01,
            ..sweep
        };
        let cert = relaxed.certify(&samples).unwrap();
        assert!(cert.min_clearance_m >= truth - 0.01 && cert.min_clearance_m <= truth + 1e-9);
    }

    #[test]
    fn a_plan_whose_samples_keep_the_clearance_but_whose_motion_does_not_is_refused() {
        // Eleven samples: the closest approach falls between two of them.
        let probe = case1(0.0, 11);
        let model = probe.robot().as_ref();
        let segment = turn(model, 3.0 - 0.6);
        let world = probe.collision_world();
        let plan = assemble_plan(&probe, PlannerKind::Benchmark, &[segment], &world).unwrap();
        let mut data = model.create_data();
        let at_samples = plan
            .samples
            .iter()
            .map(|s| {
                forward_kinematics(model, &mut data, &s.platform, &s.q);
                world.robot_clearance(model, &data, 1.0).distance_m
            })
            .fold(f64::INFINITY, f64::min);
        let truth = dense_min(&probe, &segment, 20_000);
        assert!(at_samples > truth + 1e-4, "{at_samples} vs {truth}");
        let certified = plan.feasibility.min_clearance_m.unwrap();
        assert!(certified <= truth + 1e-9 && certified > truth - 1e-3);
        assert_eq!(plan.segments[0].min_clearance_m, Some(certified));
        // Required between the true minimum and the samples' minimum: refused, with the
        // shortfall named.
        let required = 0.5 * (truth + at_samples);
        let job = case1(required, 11);
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[segment], &world).unwrap();
        assert!(!plan.feasible);
        let v = &plan.feasibility.violations;
        assert_eq!(v.len(), 1, "{}", plan.feasibility.describe());
        assert_eq!(v[0].check, Check::Clearance);
        assert!(v[0].amount >= required - truth - 1e-9, "{:?}", v[0]);
        assert!(v[0].detail.contains("wall x_max"), "{}", v[0].detail);
        // Required below the true minimum: feasible.
        let job = case1(truth - 0.001, 11);
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &[segment], &world).unwrap();
        assert!(plan.feasible, "{}", plan.feasibility.describe());
    }

    /// The certificate of one pass over the intervals, in order, on one thread.
    fn one_pass(
        sweep: &SegmentSweep<'_>,
        samples: &[(f64, Vector3<f64>, Vector6<f64>)],
    ) -> Result<SegmentCertificate, TaskLineError> {
        let mut data = sweep.model.create_data();
        let ends: Vec<End> = samples
            .iter()
            .map(|&(s, p, q)| sweep.end(&mut data, s, p, q))
            .collect();
        let floor_m = refinement_floor_m(&ends);
        let mut cert = SegmentCertificate::clear();
        for pair in ends.windows(2) {
            sweep.interval(&mut data, &pair[0], &pair[1], 0, floor_m, &mut cert)?;
        }
        Ok(cert)
    }

    #[test]
    fn a_segment_certified_in_parallel_pieces_gets_the_certificate_of_one_pass() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let job = case1(0.02, 101);
        let model = job.robot().as_ref();
        let world = job.collision_world();
        let bounds = SweepBounds::new(model);
        let mut data = model.create_data();
        // Every segment of the benchmark plan (platform and arm moves, task lines), and a turn
        // near a wall whose closest approach lies in a later piece than the first.
        let mut segments = crate::planning::test_jobs::benchmark_segments_of(&job);
        segments.push(turn(model, 3.0 - 0.58));
        let plan = assemble_plan(&job, PlannerKind::Benchmark, &segments, &world).unwrap();
        let mut later_piece = 0;
        for (segment, summary) in segments.iter().zip(&plan.segments) {
            let [first, last] = summary.samples;
            let tf = segment.time_law.duration_s();
            let states: Vec<_> = (first..=last)
                .map(|i| {
                    let local = tf * (i - first) as f64 / (last - first) as f64;
                    let s = &plan.samples[i];
                    (segment.time_law.eval(local).0, s.platform, s.q)
                })
                .collect();
            let segment_bounds = match &segment.motion {
                SegmentMotion::Platform { q, .. } => bounds.with_arm_at(model, &mut data, q),
                _ => bounds,
            };
            let sweep = SegmentSweep {
                model,
                world: &world,
                bounds: &segment_bounds,
                segment,
                required_m: 0.02,
            };
            let expected = one_pass(&sweep, &states);
            let got = pool.install(|| sweep.certify(&states));
            assert_eq!(got, expected, "{:?}", segment.kind);
            if let Ok(cert) = expected
                && cert.min_clearance_m < CLEARANCE_REPORT_CAP_M
                && cert.nearest_at_s > INTERVALS_PER_PIECE as f64 / (last - first) as f64
            {
                later_piece += 1;
            }
        }
        assert!(
            later_piece > 0,
            "every nearest approach lies in a first piece"
        );
    }

    #[test]
    fn a_later_piece_replaces_a_bound_or_an_excess_only_when_strictly_beyond_it() {
        let earlier = SegmentCertificate {
            min_clearance_m: 0.1,
            nearest_at_s: 0.2,
            limit_excess_rad: 0.01,
            limit_joint: 2,
            uncertified_intervals: 1,
            ..SegmentCertificate::clear()
        };
        let tie = SegmentCertificate {
            nearest_at_s: 0.7,
            limit_joint: 4,
            ..earlier
        };
        let mut merged = earlier;
        merged.absorb(&tie);
        assert_eq!(merged.nearest_at_s, 0.2);
        assert_eq!(merged.limit_joint, 2);
        assert_eq!(merged.uncertified_intervals, 2);
        let beyond = SegmentCertificate {
            min_clearance_m: 0.05,
            limit_excess_rad: 0.02,
            ..tie
        };
        merged.absorb(&beyond);
        assert_eq!(
            (
                merged.min_clearance_m,
                merged.nearest_at_s,
                merged.limit_joint
            ),
            (0.05, 0.7, 4)
        );
        assert_eq!(merged.limit_excess_rad, 0.02);
        assert_eq!(merged.uncertified_intervals, 3);
    }

    #[test]
    fn the_displacement_bound_holds_for_random_arm_moves() {
        use rand::{RngExt, SeedableRng};
        let model = RobotModel::vincitech();
        let bounds = SweepBounds::new(&model);
        let mut data = model.create_data();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let platform = Vector3::new(0.3, -0.2, 0.7);
        let points = |data: &mut RobotData, q: &Vector6<f64>| {
            forward_kinematics(&model, data, &platform, q);
            model
                .links
                .iter()
                .flat_map(|l| {
                    let pose = data.world_from_frame[l.body];
                    [pose * l.start_in_body, pose * l.end_in_body]
                })
                .collect::<Vec<_>>()
        };
        for _ in 0..200 {
            let q0 = Vector6::from_fn(|i, _| rng.random_range(model.q_lower[i]..model.q_upper[i]));
            let qf = Vector6::from_fn(|i, _| rng.random_range(model.q_lower[i]..model.q_upper[i]));
            let path =
                QuarticPath::new(q0, qf, Vector6::from_fn(|_, _| rng.random_range(-3.0..3.0)));
            let (a, b) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let (a, b) = (f64::min(a, b), f64::max(a, b));
            let (lo, hi) = path.range_on(a, b);
            let qa = path.eval(a).0;
            let ex = (hi - qa).sup(&(qa - lo));
            let bound = bounds.displacement_m(&ex, 0.0, 0.0);
            let start = points(&mut data, &qa);
            for k in 0..=50 {
                let q = path.eval(a + (b - a) * k as f64 / 50.0).0;
                let moved = points(&mut data, &q)
                    .iter()
                    .zip(&start)
                    .map(|(p, p0)| (p - p0).norm())
                    .fold(0.0, f64::max);
                assert!(moved <= bound + 1e-12, "{moved} > {bound}");
            }
        }
    }

    #[test]
    fn the_joint_path_bound_of_a_task_line_holds_along_case_1s_lines() {
        let job = case1(0.02, 101);
        let model = job.robot().as_ref();
        let bounds = SweepBounds::new(model);
        let plan = crate::planning::plan_benchmark(&job).unwrap();
        let mut data = model.create_data();
        let (mut checked, mut tight) = (0, 0);
        for stop in &plan.stops {
            let task = &job.tasks()[stop.task];
            let config = crate::planning::choose_task_configuration(
                model,
                &mut data,
                &stop.platform,
                task,
                &crate::planning::TaskMargins {
                    singularity: 0.01,
                    clearance_m: 0.0,
                },
                None,
                &model.q_rest,
            )
            .unwrap();
            let line = config.line;
            let d = line.displacement_in_base();
            let v = Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0);
            // Walk the whole line finely, accumulating the joint path length from anchors
            // that move on every 50 steps (the bound from σ_min and |ℓ|) and on every 1000
            // steps (the bound from σ_min and the joint rate at the anchor), and compare it at
            // every step with both bounds.
            let steps = 20_000;
            let mut q = line.q_start;
            let (mut anchor, mut sigma0, mut length) = (0.0, 0.0, 0.0);
            let (mut far_anchor, mut far_sigma, mut far_rate, mut far_length) =
                (0.0, 0.0, 0.0, 0.0);
            for k in 0..=steps {
                let lambda = k as f64 / steps as f64;
                let next = line
                    .joint_state(model, &mut data, lambda, 0.0, 0.0, &q)
                    .unwrap()
                    .q;
                length += (next - q).norm();
                far_length += (next - q).norm();
                q = next;
                if k % 1000 == 0 {
                    far_sigma = min_singular_value(&data.jacobian);
                    let rate = data.jacobian.lu().solve(&v).unwrap().norm();
                    assert!(rate * far_sigma <= line.length_m() * (1.0 + 1e-12));
                    (far_anchor, far_rate, far_length) = (lambda, rate, 0.0);
                } else if let Some(e) = bounds.line_joint_path_bound(
                    far_sigma,
                    far_rate * far_sigma,
                    lambda - far_anchor,
                ) {
                    assert!(
                        far_length <= e + 1e-12,
                        "{far_length} > {e} at λ = {lambda}"
                    );
                    tight += 1;
                }
                if k % 50 == 0 {
                    (anchor, sigma0, length) = (lambda, min_singular_value(&data.jacobian), 0.0);
                    continue;
                }
                let dl = lambda - anchor;
                if let Some(e) = bounds.line_joint_path_bound(sigma0, line.length_m(), dl) {
                    assert!(length <= e + 1e-12, "{length} > {e} at λ = {lambda}");
                    checked += 1;
                }
            }
        }
        assert!(
            tight > 1_000,
            "the rate bound applied at only {tight} points"
        );
        assert!(
            checked > 20_000,
            "the bound applied at only {checked} points"
        );
    }

    #[test]
    fn the_platform_lever_of_a_tucked_arm_bounds_every_point_of_a_turning_robot() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let bounds = SweepBounds::new(&model).with_arm_at(&model, &mut data, &model.q_rest);
        assert!(bounds.platform_lever_m < SweepBounds::new(&model).platform_lever_m);
        let points = |data: &mut RobotData, p: &Vector3<f64>| {
            forward_kinematics(&model, data, p, &model.q_rest);
            let mut pts: Vec<_> = model
                .links
                .iter()
                .flat_map(|l| {
                    let pose = data.world_from_frame[l.body];
                    [pose * l.start_in_body, pose * l.end_in_body]
                })
                .collect();
            let half = [model.platform.half_x_m, model.platform.half_y_m];
            for (sx, sy) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let corner = nalgebra::Point3::new(sx * half[0], sy * half[1], 0.0);
                pts.push(data.world_from_platform * corner);
            }
            pts
        };
        let from = Vector3::new(0.5, -0.3, 0.2);
        let start = points(&mut data, &from);
        for k in 1..=40 {
            let to = from + Vector3::new(0.01 * k as f64, -0.02 * k as f64, 0.07 * k as f64);
            let d = to - from;
            let bound = bounds.displacement_m(&Vector6::zeros(), d.x.hypot(d.y), d.z.abs());
            let moved = points(&mut data, &to)
                .iter()
                .zip(&start)
                .map(|(p, p0)| (p - p0).norm())
                .fold(0.0, f64::max);
            assert!(moved <= bound + 1e-12, "{moved} > {bound}");
        }
    }
}
