//! Turn a list of segments into a sampled, checked [`Plan`].

use super::check::feasibility::{BoundaryStart, check_samples};
use super::error::PlanError;
use super::plan::{Plan, Stop};
use crate::collision::CollisionWorld;
use crate::dynamics::Energy;
use crate::job::{Job, PlannerKind};
use crate::kinematics::inverse_kinematics;
use crate::robot::N_JOINTS;
use crate::trajectory::{
    Sample, SegmentKind, SegmentMotion, SegmentStart, SegmentSummary, motion_of, sample_segment,
    segment_state,
};
use nalgebra::Vector3;
use rayon::prelude::*;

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

/// A segment sampled on its own: its energy lower bound, energy and `n` samples.
type Sampled = (f64, Energy, Vec<Sample>);

/// Every segment sampled (`n` samples each, times from the plan start), in segment order.
/// A task line's joints follow on from the last sample before it (branch continuity), so a
/// run of segments is sampled in order up to its last task line; the runs, each starting
/// after a platform or arm move whose last sample does not depend on what came before it,
/// are sampled in parallel. The first failing segment in plan order is the error.
fn sample_runs(
    model: &crate::robot::RobotModel,
    segments: &[crate::trajectory::Segment],
    n: usize,
) -> Result<Vec<Sampled>, PlanError> {
    let mut t0_s = Vec::with_capacity(segments.len());
    let mut t = 0.0;
    for seg in segments {
        t0_s.push(t);
        t += seg.time_law.duration_s();
    }
    let run_starts: Vec<usize> = (0..segments.len())
        .filter(|&k| k == 0 || !matches!(segments[k - 1].motion, SegmentMotion::Line { .. }))
        .collect();
    let runs: Vec<Vec<Result<Sampled, PlanError>>> =
        run_starts
            .par_iter()
            .enumerate()
            .map_init(
                || model.create_data(),
                |data, (r, &first)| {
                    let end = run_starts.get(r + 1).copied().unwrap_or(segments.len());
                    let mut q_hint = model.q_rest;
                    if first > 0 {
                        // The arm joints of the previous (platform or arm) move's last sample.
                        let prev = &segments[first - 1];
                        let tf = prev.time_law.duration_s();
                        let t_last = tf / (n - 1) as f64 * (n - 1) as f64;
                        if let Ok((q, _, _)) = segment_state(model, data, prev, t_last, &q_hint) {
                            q_hint = q.fixed_rows::<N_JOINTS>(3).into_owned();
                        }
                    }
                    let mut run = Vec::with_capacity(end - first);
                    for index in first..end {
                        let seg = &segments[index];
                        let start = SegmentStart {
                            t0_s: t0_s[index],
                            index,
                            q_hint,
                        };
                        let lower_bound_j = segment_lower_bound(model, data, seg);
                        let mut out = Vec::with_capacity(n);
                        let sampled = sample_segment(model, data, seg, n, &start, &mut out)
                            .map_err(|err| PlanError::Segment {
                                segment: index,
                                task: seg.task,
                                kind: seg.kind,
                                reason: err.to_string(),
                            });
                        let failed = sampled.is_err();
                        run.push(sampled.map(|e| (lower_bound_j, e, out)));
                        if failed {
                            break;
                        }
                        q_hint = run_last_q(&run).unwrap_or(q_hint);
                    }
                    run
                },
            )
            .collect();
    runs.into_iter().flatten().collect()
}

/// The arm joints of the last sample of the last segment sampled in `run`.
fn run_last_q(run: &[Result<Sampled, PlanError>]) -> Option<nalgebra::Vector6<f64>> {
    match run.last() {
        Some(Ok((_, _, samples))) => samples.last().map(|s| s.q),
        _ => None,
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
    let sampled = sample_runs(model, segments, n)?;
    let mut samples: Vec<Sample> = Vec::with_capacity(segments.len() * n);
    let mut summaries = Vec::with_capacity(segments.len());
    let mut t0 = 0.0;
    let mut energy = Energy::default();
    let mut boundary_starts = Vec::with_capacity(segments.len().saturating_sub(1));
    for (seg, (lower_bound_j, e, scratch)) in segments.iter().zip(sampled) {
        let first = samples.len().saturating_sub(1);
        let skip = usize::from(!samples.is_empty());
        if skip == 1 {
            boundary_starts.push(BoundaryStart {
                sample: first,
                state: scratch[0],
            });
        }
        samples.extend_from_slice(&scratch[skip..]);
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
        .collect::<Vec<Stop>>();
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
        order: stops.iter().map(|s| s.task).collect(),
        stops,
        segments: summaries,
        feasibility,
        optimization: None,
        pareto: None,
        motion: motion_of(segments),
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::test_jobs::{benchmark_segments_of, case};
    use crate::trajectory::Segment;

    /// Every segment sampled in plan order, each task line's hint the last sample before it.
    fn sampled_in_order(job: &Job, segments: &[Segment], n: usize) -> Vec<Sampled> {
        let model = job.robot().as_ref();
        let mut data = model.create_data();
        let (mut t0, mut q_hint) = (0.0, model.q_rest);
        let mut all = Vec::new();
        for (index, seg) in segments.iter().enumerate() {
            let start = SegmentStart {
                t0_s: t0,
                index,
                q_hint,
            };
            let lower_bound_j = segment_lower_bound(model, &mut data, seg);
            let mut out = Vec::new();
            let e = sample_segment(model, &mut data, seg, n, &start, &mut out).unwrap();
            q_hint = out.last().unwrap().q;
            t0 += seg.time_law.duration_s();
            all.push((lower_bound_j, e, out));
        }
        all
    }

    #[test]
    fn segments_sampled_in_parallel_runs_are_the_segments_sampled_in_order_bit_for_bit() {
        let job = case(3);
        let segments = benchmark_segments_of(&job);
        assert!(
            segments
                .iter()
                .any(|s| matches!(s.motion, SegmentMotion::Line { .. }))
        );
        let n = job.planner().samples_per_segment();
        let expected = sampled_in_order(&job, &segments, n);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let got = pool.install(|| sample_runs(job.robot().as_ref(), &segments, n).unwrap());
            assert_eq!(got.len(), expected.len());
            for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
                assert_eq!(a.0.to_bits(), b.0.to_bits(), "segment {k} lower bound");
                assert_eq!(a.1, b.1, "segment {k} energy");
                assert_eq!(a.2, b.2, "segment {k} samples");
            }
        }
    }

    #[test]
    fn the_first_segment_that_cannot_be_followed_is_the_error() {
        let job = case(3);
        let mut segments = benchmark_segments_of(&job);
        // Two task lines moved out of reach: the earlier one is reported.
        let lines: Vec<usize> = (0..segments.len())
            .filter(|&k| matches!(segments[k].motion, SegmentMotion::Line { .. }))
            .collect();
        let (early, late) = (lines[0], lines[lines.len() - 1]);
        for k in [late, early] {
            if let SegmentMotion::Line { line, .. } = &mut segments[k].motion {
                line.end_in_base.x += 10.0;
            }
        }
        let n = job.planner().samples_per_segment();
        match sample_runs(job.robot().as_ref(), &segments, n) {
            Err(PlanError::Segment { segment, .. }) => assert_eq!(segment, early),
            other => panic!(
                "expected segments[{early}] to fail, got {:?}",
                other.map(|_| ())
            ),
        }
    }
}
