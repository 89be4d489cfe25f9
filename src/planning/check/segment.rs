//! The sampled check of one segment: its energy (4.32)–(4.42) and every penalty — joint
//! limits (4.40), motion limits, tipping, and the clearance at and between the samples — in
//! one pass over the Newton–Euler model. The optimizer's stage 2 ranks candidates by it; the
//! benchmark planner checks its paths with it.

use crate::collision::CollisionWorld;
use crate::dynamics::{edge_normal_forces, tipping_deficit};
use crate::job::Job;
use crate::kinematics::{
    carry_link_ends, place_link_ends, place_link_ends_on_platform, world_frames_from_joints,
};
use crate::planning::timing::motion_limits::state_excess;
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{
    LineTable, QuarticPath, Segment, SegmentKind, SegmentMotion, walk_segment_with,
};
use nalgebra::Point3;
use nalgebra::{Vector3, Vector6};
use std::f64::consts::PI;

/// What a segment costs and how far it is from feasible.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SegmentCheck {
    pub energy_j: f64,
    /// (4.40): `1000 Σ_i ∫ (π/18 + excess_i)² dt` over the samples beyond a limit.
    pub joint_limit_penalty: f64,
    /// Largest shortfall of the distance from the world below the clearance at a sample
    /// (penetration plus `planner.clearance_m` and the certificate's tightness) [m], and the
    /// fraction of samples short of it.
    pub collision_depth_m: f64,
    pub collision_fraction: f64,
    /// Largest edge-force shortfall below the tipping margin [N].
    pub tipping_deficit_n: f64,
    /// Largest excess of a velocity, acceleration or torque limit of the robot at a sample,
    /// each limit used to [`crate::planning::LIMIT_USE`] (in the limit's unit).
    pub motion_limit_excess: f64,
    /// The task line could not be followed.
    pub line_failed: bool,
}

impl SegmentCheck {
    /// Total graded penalty; 0 when feasible.
    pub fn penalty(&self) -> f64 {
        let mut p = self.joint_limit_penalty;
        if self.collision_depth_m > 0.0 {
            p += 1e3 * (1.0 + 10.0 * self.collision_depth_m + self.collision_fraction);
        }
        if self.tipping_deficit_n > 0.0 {
            p += 1e3 * (1.0 + 0.01 * self.tipping_deficit_n);
        }
        if self.motion_limit_excess > 0.0 {
            p += 1e3 * (1.0 + self.motion_limit_excess);
        }
        if self.line_failed {
            p += 1e6;
        }
        p
    }
}

/// The link capsules' end points and the footprint's corners at the last sample, to estimate
/// how far the robot moved from one sample to the next (the chord of its sweep).
struct RobotPoints {
    points: [Point3<f64>; MAX_POINTS],
    len: usize,
}

/// Most points [`RobotPoints`] keeps (two per link, four corners); for robots with more links
/// the samples alone are checked (the plan's certificate still covers the motion between).
const MAX_POINTS: usize = 64;

impl Default for RobotPoints {
    fn default() -> Self {
        RobotPoints {
            points: [Point3::origin(); MAX_POINTS],
            len: 0,
        }
    }
}

impl RobotPoints {
    /// Record the points of the configuration whose link end points and platform pose `data`
    /// holds and return the largest distance any of them moved since the last call (0 on
    /// the first).
    fn advance(&mut self, model: &RobotModel, data: &RobotData) -> f64 {
        let p = &model.platform;
        let corners = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].map(|(sx, sy)| {
            data.world_from_platform * Point3::new(sx * p.half_x_m, sy * p.half_y_m, 0.0)
        });
        let n = 2 * data.link_ends_in_world.len() + corners.len();
        if n > MAX_POINTS {
            return 0.0;
        }
        let mut moved = 0.0f64;
        let mut k = 0;
        let mut push = |x: Point3<f64>, k: &mut usize| {
            if self.len == n {
                moved = moved.max((x - self.points[*k]).norm());
            }
            self.points[*k] = x;
            *k += 1;
        };
        for ends in &data.link_ends_in_world {
            push(ends[0], &mut k);
            push(ends[1], &mut k);
        }
        for c in corners {
            push(c, &mut k);
        }
        self.len = n;
        moved
    }
}

/// Gaps beyond the clearance up to which distances are resolved for the interval rule [m]:
/// more than the sweep between two samples of any admissible segment.
const SWEEP_ALLOWANCE_CAP_M: f64 = 0.1;

/// The joint-limit penalty (4.40) of an arm move between its `n` samples: the Bernstein
/// enclosure of each joint over each interval whose end samples are within the limits
/// ([`QuarticPath::range_on`]); 0 for other segments, and 0 without looking at the intervals
/// when the bound of every interval's enclosure ([`QuarticPath::range_bound`]) keeps the
/// limits.
fn limits_between_samples(model: &RobotModel, segment: &Segment, n: usize) -> f64 {
    let SegmentMotion::Arm { path, .. } = &segment.motion else {
        return 0.0;
    };
    let (lo, hi) = path.range_bound();
    if (0..N_JOINTS).all(|i| lo[i] >= model.q_lower[i] && hi[i] <= model.q_upper[i]) {
        return 0.0;
    }
    let tf = segment.time_law.duration_s();
    let dt = tf / (n - 1) as f64;
    let mut penalty = 0.0;
    let mut s_prev = 0.0;
    for k in 1..n {
        let s = if k == n - 1 {
            1.0
        } else {
            segment.time_law.eval(dt * k as f64).0
        };
        let (lo, hi) = path.range_on(s_prev, s);
        let (qa, qb) = (path.eval(s_prev).0, path.eval(s).0);
        if model.limit_excess(&qa) <= 0.0 && model.limit_excess(&qb) <= 0.0 {
            for i in 0..N_JOINTS {
                let excess = (model.q_lower[i] - lo[i]).max(hi[i] - model.q_upper[i]);
                if excess > 0.0 {
                    penalty += 1000.0 * (PI / 18.0 + excess).powi(2) * dt;
                }
            }
        }
        s_prev = s;
    }
    penalty
}

/// Most halvings of an interval of a platform move where the midpoint rule falls short.
const PLATFORM_REFINEMENTS: u32 = 3;

/// The arm's frames at rest in the platform frame and the displacement bounds of the robot
/// carrying it, for refining the clearance between a platform move's samples.
struct PlatformSweep {
    parent_from_child: [crate::math::Pose; N_JOINTS],
    base_from_frame: [crate::math::Pose; N_JOINTS + 1],
    bounds: crate::planning::SweepBounds,
}

impl PlatformSweep {
    /// The frames of the arm at rest and the sweep bounds, computed in the scratch `data`.
    fn new(
        model: &RobotModel,
        data: &mut RobotData,
        segment: &Segment,
        q_hint: &Vector6<f64>,
    ) -> Self {
        let q = match &segment.motion {
            SegmentMotion::Platform { q, .. } => *q,
            _ => *q_hint,
        };
        crate::kinematics::forward_kinematics_base(model, data, &q);
        let (parent_from_child, base_from_frame) = (data.parent_from_child, data.base_from_frame);
        let bounds = crate::planning::SweepBounds::new(model).with_arm_at(model, data, &q);
        PlatformSweep {
            parent_from_child,
            base_from_frame,
            bounds,
        }
    }

    /// Distance of the robot from the world at path coordinate `s` of `path` [m].
    fn distance_m(
        &self,
        model: &RobotModel,
        world: &CollisionWorld,
        data: &mut RobotData,
        path: &QuarticPath<3>,
        s: f64,
        cap_m: f64,
    ) -> f64 {
        data.parent_from_child = self.parent_from_child;
        data.base_from_frame = self.base_from_frame;
        crate::kinematics::place_frames_in_world(model, data, &path.eval(s).0);
        world.robot_world_clearance(model, data, cap_m).distance_m
    }

    /// How far the robot may come within `required_m` of the world between path coordinates
    /// `a.0` and `b.0` of `path` where it keeps distances `a.1`, `b.1` (0 when certified): the
    /// distance over an interval stays above that at either end less the largest displacement
    /// of a robot point from there (bounded from the path's certified range), the interval
    /// halved up to [`PLATFORM_REFINEMENTS`] times where that falls short.
    #[allow(clippy::too_many_arguments)]
    fn shortfall_m(
        &self,
        model: &RobotModel,
        world: &CollisionWorld,
        data: &mut RobotData,
        path: &QuarticPath<3>,
        a: (f64, f64),
        b: (f64, f64),
        required_m: f64,
    ) -> f64 {
        self.interval(model, world, data, path, a, b, required_m, 0)
    }

    #[allow(clippy::too_many_arguments)]
    fn interval(
        &self,
        model: &RobotModel,
        world: &CollisionWorld,
        data: &mut RobotData,
        path: &QuarticPath<3>,
        (sa, da): (f64, f64),
        (sb, db): (f64, f64),
        required_m: f64,
        depth: u32,
    ) -> f64 {
        let (lo, hi) = path.range_on(sa.min(sb), sa.max(sb));
        let from = |s: f64| {
            let p = path.eval(s).0;
            let ex = (hi - p).sup(&(p - lo));
            self.bounds
                .displacement_m(&Vector6::zeros(), ex.x.hypot(ex.y), ex.z)
        };
        let bound = (da - from(sa)).max(db - from(sb));
        let shortfall = required_m - bound;
        if shortfall <= 0.0 || depth >= PLATFORM_REFINEMENTS {
            return shortfall.max(0.0);
        }
        let sm = 0.5 * (sa + sb);
        let dm = self.distance_m(
            model,
            world,
            data,
            path,
            sm,
            required_m + SWEEP_ALLOWANCE_CAP_M,
        );
        if dm < required_m {
            return required_m - dm;
        }
        let left = self.interval(
            model,
            world,
            data,
            path,
            (sa, da),
            (sm, dm),
            required_m,
            depth + 1,
        );
        let right = self.interval(
            model,
            world,
            data,
            path,
            (sm, dm),
            (sb, db),
            required_m,
            depth + 1,
        );
        left.max(right)
    }
}

/// Evaluate a segment over `n` samples: energy (4.32)–(4.42) and every penalty in one pass.
pub fn check_segment(
    job: &Job,
    world: &CollisionWorld,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
) -> SegmentCheck {
    check_segment_with(job, world, data, segment, n, q_hint, None)
}

/// [`check_segment`] with a task line's joints from its tabulated joint path where `table`
/// is given ([`LineTable`]).
pub fn check_segment_with(
    job: &Job,
    world: &CollisionWorld,
    data: &mut RobotData,
    segment: &Segment,
    n: usize,
    q_hint: &Vector6<f64>,
    table: Option<&LineTable>,
) -> SegmentCheck {
    let model = job.robot().as_ref();
    let tipping_margin = job.planner().tipping_margin_n();
    let collisions = !matches!(segment.kind, SegmentKind::TaskIn | SegmentKind::TaskOut);
    let required_m = job.required_clearance_m() + crate::planning::TIGHTNESS_M;
    let cap_m = required_m + SWEEP_ALLOWANCE_CAP_M;
    let mut points = RobotPoints::default();
    let tf = segment.time_law.duration_s();
    let dt = tf / (n - 1) as f64;
    let mut out = SegmentCheck {
        joint_limit_penalty: limits_between_samples(model, segment, n),
        ..SegmentCheck::default()
    };
    let mut hits = 0usize;
    // The previous sample's distance from the world and path coordinate.
    let mut previous: Option<(f64, f64)> = None;
    let mut rest_frames: Option<PlatformSweep> = None;
    let limits = model.limits.scaled(crate::planning::LIMIT_USE);
    let carried = match &segment.motion {
        SegmentMotion::Platform { q, .. } if collisions => {
            place_link_ends_on_platform(model, data, q);
            true
        }
        _ => false,
    };
    let walked = walk_segment_with(model, data, segment, n, q_hint, table, |data, s| {
        let q = s.q;
        if limits.any() {
            let tau_arm = data.generalized_forces.fixed_rows::<6>(3).into_owned();
            state_excess(
                &limits,
                &s.qd.fixed_rows::<3>(0).into_owned(),
                &s.qdd.fixed_rows::<3>(0).into_owned(),
                &s.qd.fixed_rows::<6>(3).into_owned(),
                &tau_arm,
                |_, amount, _| out.motion_limit_excess = out.motion_limit_excess.max(amount),
            );
        }
        let edges = edge_normal_forces(model, data);
        out.tipping_deficit_n = out
            .tipping_deficit_n
            .max(tipping_deficit(&edges, tipping_margin));
        let qa = Vector6::from_fn(|i, _| q[3 + i]);
        for i in 0..N_JOINTS {
            let excess = (model.q_lower[i] - qa[i]).max(qa[i] - model.q_upper[i]);
            if excess > 0.0 {
                out.joint_limit_penalty += 1000.0 * (PI / 18.0 + excess).powi(2) * dt;
            }
        }
        if collisions {
            let platform = Vector3::new(q[0], q[1], q[2]);
            let clearance = if carried {
                // A platform move carries the arm at rest: its link end points move rigidly
                // with the platform, and only the distance from the world changes (the
                // distance from its own platform is that of the stop).
                carry_link_ends(data, &platform);
                world.robot_world_clearance_of_link_ends(
                    model,
                    &data.link_ends_in_world,
                    &data.world_from_platform,
                    cap_m,
                )
            } else {
                // The sample's Newton–Euler pass has just evaluated its joint transforms.
                world_frames_from_joints(model, data, &platform);
                place_link_ends(model, data);
                let (clearance, own) = world.arm_clearances_of_link_ends(
                    model,
                    &data.link_ends_in_world,
                    &data.world_from_platform,
                    cap_m,
                );
                clearance.min(own)
            };
            // At the sample, and over the interval from the previous one by the midpoint rule:
            // the distance stays above (d_prev + d − sweep) / 2, with the sweep estimated
            // from the two samples' coordinates (the plan's certificate bounds it exactly).
            let d = clearance.distance_m;
            let mut depth = clearance.deficit_m(required_m);
            let sweep = points.advance(model, data);
            let path_s = segment.time_law.eval(s.t_s).0;
            if let Some((dp, sp)) = previous {
                let between = required_m - 0.5 * (dp + d - sweep);
                // A platform move passing an obstacle at the clearance: the rule is refined
                // on the interval (the samples themselves keep the clearance).
                let refined = match &segment.motion {
                    SegmentMotion::Platform { path, .. } if between > 0.0 && depth <= 0.0 => {
                        let rest = rest_frames.get_or_insert_with(|| {
                            PlatformSweep::new(model, data, segment, q_hint)
                        });
                        rest.shortfall_m(
                            model,
                            world,
                            data,
                            path,
                            (sp, dp),
                            (path_s, d),
                            required_m,
                        )
                    }
                    _ => between,
                };
                depth = depth.max(refined);
            }
            previous = Some((d, path_s));
            if depth > 0.0 {
                hits += 1;
                out.collision_depth_m = out.collision_depth_m.max(depth);
            }
        }
    });
    match walked {
        Ok(energy) => {
            out.collision_fraction = hits as f64 / n as f64;
            out.energy_j = energy.total_j();
        }
        Err(_) => out.line_failed = true,
    }
    out
}
