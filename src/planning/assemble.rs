//! Turn a list of segments into a sampled, checked [`Plan`].

use super::feasibility::{BoundaryStart, check_samples};
use super::{Plan, Stop};
use crate::collision::CollisionWorld;
use crate::dynamics::Energy;
use crate::job::{Job, PlannerKind};
use crate::kinematics::inverse_kinematics;
use crate::robot::N_JOINTS;
use crate::trajectory::{
    Sample, SegmentKind, SegmentMotion, SegmentStart, SegmentSummary, sample_segment,
};
use nalgebra::Vector3;

/// Why a planner could not produce a plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A task (0-based `tasks[i]` of the job document) cannot be planned.
    #[error("tasks[{task}]: {reason}")]
    Task { task: usize, reason: String },
    /// No platform stop serves a task: the check that blocks it and how far it is missed
    /// (in the check's unit).
    #[error("tasks[{task}]: {reason}")]
    Blocked {
        task: usize,
        check: super::BlockingCheck,
        amount: f64,
        reason: String,
    },
    /// A segment (0-based `segments[k]` of the plan) cannot be followed.
    #[error("segments[{segment}] ({kind:?} of tasks[{task}]): {reason}")]
    Segment {
        segment: usize,
        task: usize,
        kind: SegmentKind,
        reason: String,
    },
    /// `planner.cycle_time_s` is shorter than the fastest plan the robot's limits allow on
    /// the chosen paths.
    #[error(
        "planner.cycle_time_s = {cycle_time_s:.3} s is shorter than the fastest feasible plan \
         on the chosen paths, {fastest_s:.3} s"
    )]
    CycleTime { cycle_time_s: f64, fastest_s: f64 },
    #[error("plan cancelled")]
    Cancelled,
}

fn wheel_and_centre_path(model: &crate::robot::RobotModel, samples: &[Sample]) -> (f64, f64) {
    let wheels = &model.platform.wheels_in_platform;
    let world = |p: &Vector3<f64>, w: &Vector3<f64>| {
        let (s, c) = p.z.sin_cos();
        (p.x + c * w.x - s * w.y, p.y + s * w.x + c * w.y)
    };
    let (mut wheel, mut centre) = (0.0, 0.0);
    for pair in samples.windows(2) {
        let (a, b) = (&pair[0].platform, &pair[1].platform);
        centre += (b.xy() - a.xy()).norm();
        for w in wheels {
            let (ax, ay) = world(a, w);
            let (bx, by) = world(b, w);
            wheel += (bx - ax).hypot(by - ay); // (4.13)
        }
    }
    (wheel, centre)
}

/// Potential energy of the arm links [J] with the platform at `platform` and the arm at `q`.
fn arm_potential_j(
    model: &crate::robot::RobotModel,
    data: &mut crate::robot::RobotData,
    platform: &Vector3<f64>,
    q: &nalgebra::Vector6<f64>,
) -> f64 {
    crate::kinematics::forward_kinematics(model, data, platform, q);
    (0..N_JOINTS)
        .map(|j| {
            let b = &model.bodies[j];
            let z = (data.world_from_frame[j + 1] * nalgebra::Point3::from(b.com_in_body)).z;
            b.mass_kg * model.gravity_m_s2 * z
        })
        .sum()
}

/// A physical lower bound on a segment's energy at its duration, without regeneration:
/// a platform move of straight distance d in time T needs at least `m_total d² / T²`
/// (peak kinetic energy ≥ ½ m (d/T)², paid to accelerate and again to brake); an arm move
/// at least its gain of potential energy.
pub fn segment_lower_bound(
    model: &crate::robot::RobotModel,
    data: &mut crate::robot::RobotData,
    seg: &crate::trajectory::Segment,
) -> f64 {
    let tf = seg.time_law.duration_s();
    match &seg.motion {
        SegmentMotion::Platform { path, .. } => {
            let d = (path.eval(1.0).0.xy() - path.eval(0.0).0.xy()).norm();
            model.total_mass_kg * d * d / (tf * tf)
        }
        SegmentMotion::Arm { platform, path } => {
            let (a, b) = (path.eval(0.0).0, path.eval(1.0).0);
            (arm_potential_j(model, data, platform, &b)
                - arm_potential_j(model, data, platform, &a))
            .max(0.0)
        }
        SegmentMotion::Line { line, outward } => {
            // The line's end configurations: PE depends only on the tool path, which is
            // straight and horizontal for the thesis' tasks; the bound is the PE gain.
            let end = line
                .joint_state(model, data, 1.0, 0.0, 0.0, &line.q_start)
                .map(|m| m.q);
            match end {
                Ok(q_end) => {
                    let (a, b) = if *outward {
                        (q_end, line.q_start)
                    } else {
                        (line.q_start, q_end)
                    };
                    (arm_potential_j(model, data, &line.platform, &b)
                        - arm_potential_j(model, data, &line.platform, &a))
                    .max(0.0)
                }
                Err(_) => 0.0,
            }
        }
    }
}

/// Sample every segment (`samples_per_segment` each; consecutive segments share their
/// boundary sample, which stores the ending segment's state), integrate the energies, run
/// the feasibility pass on the stored samples and on the starting segment's own state at
/// every boundary (its acceleration differs from the ending segment's).
pub fn assemble_plan(
    job: &Job,
    planner: PlannerKind,
    segments: &[crate::trajectory::Segment],
    world: &CollisionWorld,
) -> Result<Plan, PlanError> {
    let model = job.robot().as_ref();
    let mut data = model.create_data();
    let n = job.planner().samples_per_segment();
    let mut samples: Vec<Sample> = Vec::with_capacity(segments.len() * n);
    let mut summaries = Vec::with_capacity(segments.len());
    let mut scratch = Vec::with_capacity(n);
    let mut t0 = 0.0;
    let mut energy = Energy::default();
    let mut q_hint = model.q_rest;
    let mut boundary_starts = Vec::with_capacity(segments.len().saturating_sub(1));
    for (index, seg) in segments.iter().enumerate() {
        scratch.clear();
        let start = SegmentStart {
            t0_s: t0,
            index,
            q_hint,
        };
        let lower_bound_j = segment_lower_bound(model, &mut data, seg);
        let e = sample_segment(model, &mut data, seg, n, &start, &mut scratch).map_err(|err| {
            PlanError::Segment {
                segment: index,
                task: seg.task,
                kind: seg.kind,
                reason: err.to_string(),
            }
        })?;
        let first = samples.len().saturating_sub(1);
        let skip = usize::from(!samples.is_empty());
        if skip == 1 {
            boundary_starts.push(BoundaryStart {
                sample: first,
                state: scratch[0],
            });
        }
        samples.extend_from_slice(&scratch[skip..]);
        q_hint = samples.last().map(|s| s.q).unwrap_or(q_hint);
        summaries.push(SegmentSummary {
            task: seg.task,
            kind: seg.kind,
            start_s: t0,
            duration_s: seg.time_law.duration_s(),
            energy: e,
            lower_bound_j,
            min_clearance_m: None,
            samples: [first, samples.len() - 1],
        });
        energy += e;
        t0 += seg.time_law.duration_s();
    }
    let stops = segments
        .iter()
        .filter(|s| s.kind == SegmentKind::ArmToTask)
        .filter_map(|s| match &s.motion {
            SegmentMotion::Arm { platform, path } => {
                let q_start = path.eval(1.0).0;
                crate::kinematics::forward_kinematics_base(model, &mut data, &q_start);
                let pose = data.base_from_frame[6];
                let label = inverse_kinematics(model, &pose)
                    .ok()
                    .and_then(|sols| {
                        sols.iter()
                            .find(|x| {
                                (0..N_JOINTS)
                                    .all(|i| crate::math::wrap_pi(x.q[i] - q_start[i]).abs() < 1e-6)
                            })
                            .map(|x| x.branch)
                    })
                    .unwrap_or([0; 3]);
                Some(Stop {
                    task: s.task,
                    platform: *platform,
                    q_start,
                    branch: label,
                })
            }
            _ => None,
        })
        .collect();
    let (wheel_path_m, centre_path_m) = wheel_and_centre_path(model, &samples);
    let (feasibility, clearances) =
        check_samples(job, &samples, &boundary_starts, segments, &summaries, world);
    for (summary, clearance) in summaries.iter_mut().zip(clearances) {
        summary.min_clearance_m = clearance;
    }
    Ok(Plan {
        planner,
        seed: job.planner().seed(),
        solver_version: env!("CARGO_PKG_VERSION").to_string(),
        feasible: feasibility.feasible,
        energy,
        wheel_path_m,
        centre_path_m,
        duration_s: t0,
        stops,
        segments: summaries,
        feasibility,
        optimization: None,
        pareto: None,
        samples,
    })
}
