//! The arm's return to rest as the time reversal of its move to the task.
//!
//! `arm_to_rest` drives the arm from the task's start configuration back to rest; with the
//! same duration it is `arm_to_task` played backwards, t ↦ tf − t. A motion played backwards
//! keeps its configurations and accelerations and flips its velocities. The Newton–Euler
//! forces (4.26)–(4.31) are even in the velocities (the Coriolis and centrifugal terms are
//! quadratic in them, gravity and inertia independent of them), and during an arm move the
//! platform stands still (no wheel friction (4.34)), so the joint torques and the floor's
//! reactions of the reversed motion are those of the forward one at tf − t, each actuator's
//! power is the negative, and |power| integrated (4.32), the joint, velocity and torque
//! limits, the clearance and the tipping margin are all the same.
//!
//! On the stage-2 variables the reversal is exact: the path q(1 − s) of
//! [`crate::trajectory::QuarticPath::with_shape`] has the same p5 and c with its end points
//! swapped (s²(1 − s)² is even and e(s) odd about s = ½), and the time law 1 − s(tf − t) of
//! (4.22) has b3 negated. So the best return is the reversed best move out: it is taken
//! from there, checked again like any candidate, and optimized on its own where the check
//! does not pass.

use crate::trajectory::{Segment, SegmentKind, SegmentMotion};

/// End points closer than this are the same configuration [rad].
const SAME_Q_RAD: f64 = 1e-9;

/// The segment whose time reversal segment `k` of `templates` is: the `arm_to_task` of the
/// same task when `k` is its `arm_to_rest` from the same platform pose, with the end points
/// swapped, the same duration and both time laws the quadratic (4.22).
pub(super) fn reversal_source(templates: &[Segment], k: usize) -> Option<usize> {
    let back = &templates[k];
    if back.kind != SegmentKind::ArmToRest || back.time_law.is_profile() {
        return None;
    }
    let SegmentMotion::Arm {
        platform: at,
        path: back_path,
    } = &back.motion
    else {
        return None;
    };
    let same =
        |a: &nalgebra::Vector6<f64>, b: &nalgebra::Vector6<f64>| (a - b).amax() <= SAME_Q_RAD;
    (0..k).rev().find(|&j| {
        let out = &templates[j];
        let SegmentMotion::Arm { platform, path } = &out.motion else {
            return false;
        };
        let (tf_out, tf_back) = (out.time_law.duration_s(), back.time_law.duration_s());
        out.kind == SegmentKind::ArmToTask
            && out.task == back.task
            && !out.time_law.is_profile()
            && platform == at
            && (tf_out - tf_back).abs() <= 1e-12 * tf_out
            && same(&path.eval(0.0).0, &back_path.eval(1.0).0)
            && same(&path.eval(1.0).0, &back_path.eval(0.0).0)
    })
}

/// The stage-2 variables of the reversed segment: p5 and c unchanged, the b3 fraction (the
/// last variable) negated.
pub(super) fn reversed_variables(x: &[f64]) -> Vec<f64> {
    let mut reversed = x.to_vec();
    if let Some(b3) = reversed.last_mut() {
        *b3 = -*b3;
    }
    reversed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::{Job, JobLimits};
    use crate::planning::optimized::SegmentProblem;
    use crate::planning::q_hints;
    use crate::trajectory::segment_state;

    fn case1() -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        Job::from_json_str(
            &std::fs::read_to_string(path).unwrap(),
            &JobLimits::default(),
        )
        .unwrap()
    }

    #[test]
    fn the_reversed_return_retraces_the_move_out_backwards_at_the_same_energy() {
        let job = case1();
        let world = job.collision_world();
        let model = job.robot().as_ref();
        let rules = crate::planning::BenchmarkRules::default();
        let templates = crate::planning::benchmark_segments(
            &job,
            &rules,
            &world,
            &crate::planning::ReachMaps::default(),
        )
        .unwrap();
        let hints = q_hints(&job, &templates).unwrap();
        let mut pairs = 0;
        for k in 0..templates.len() {
            let Some(j) = reversal_source(&templates, k) else {
                assert_ne!(templates[k].kind, SegmentKind::ArmToRest, "segment {k}");
                continue;
            };
            pairs += 1;
            let out = SegmentProblem::new(&job, &world, templates[j], hints[j]);
            let back = SegmentProblem::new(&job, &world, templates[k], hints[k]);
            // Some path shape, speed shape and time law of the move out.
            let x = [0.8, -1.3, 0.4, 2.0, -0.7, 0.1, 1.2, 0.35];
            let (seg_out, seg_back) = (out.decode(&x), back.decode(&reversed_variables(&x)));
            let tf = seg_out.time_law.duration_s();
            let mut data = model.create_data();
            for i in 0..=16 {
                let t = tf * f64::from(i) / 16.0;
                let (q, qd, qdd) =
                    segment_state(model, &mut data, &seg_back, t, &hints[k]).unwrap();
                let (q0, qd0, qdd0) =
                    segment_state(model, &mut data, &seg_out, tf - t, &hints[j]).unwrap();
                assert!((q - q0).amax() < 1e-9, "q at {t}");
                assert!((qd + qd0).amax() < 1e-9, "q̇ at {t}");
                assert!((qdd - qdd0).amax() < 1e-9, "q̈ at {t}");
            }
            // The energy from the Newton–Euler model over the samples, and every penalty.
            let (a, b) = (
                out.check(&seg_out, &mut data),
                back.check(&seg_back, &mut data),
            );
            assert!(a.energy_j > 0.0);
            assert!(
                (a.energy_j - b.energy_j).abs() <= 1e-9 * a.energy_j,
                "{a:?} {b:?}"
            );
            assert!((a.penalty() - b.penalty()).abs() <= 1e-9 * (1.0 + a.penalty()));
        }
        assert_eq!(pairs, job.tasks().len());
    }
}
