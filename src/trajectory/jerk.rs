//! The jerk of a segment's motion, `d³q/dt³` of every coordinate, at an instant.
//!
//! With `s(t)` the time law and `q(s)` the path, the chain rule on (4.10) gives
//! `q⃛ = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛`. On platform and arm moves `q(s)` is the polynomial of
//! (4.12), (4.20); on a task line the joints follow the line fraction λ(s) = 3s² − 2s³ by
//! inverse kinematics (4.21), so `q⃛ = q_λλλ λ̇³ + 3 q_λλ λ̇ λ̈ + q_λ λ⃛` with `q_λ`, `q_λλ`
//! from the Jacobian and `q_λλλ` the central difference of `q_λλ` over λ.

use super::{Segment, SegmentMotion, TaskLineError};
use crate::dynamics::Coords;
use crate::robot::{RobotData, RobotModel};
use nalgebra::Vector6;

/// Step in the line fraction of the central difference of `q_λλ`: its truncation error
/// `h² q_λλλλλ / 6` and its rounding `ε |q_λλ| / h` are both below 1e-8 relative.
const LINE_FRACTION_STEP: f64 = 1e-4;

/// The jerk `[x⃛, y⃛, θ⃛, q⃛_1..q⃛_6]` of `segment` at local time `t_s`; `q_prev` is the arm
/// configuration just before (for the branch of a task line).
pub fn segment_jerk(
    model: &RobotModel,
    data: &mut RobotData,
    segment: &Segment,
    t_s: f64,
    q_prev: &Vector6<f64>,
) -> Result<Coords, TaskLineError> {
    let law = &segment.time_law;
    let (s, sd, sdd) = law.eval(t_s);
    let sddd = law.jerk(t_s);
    let mut out = Coords::zeros();
    match &segment.motion {
        SegmentMotion::Platform { path, .. } => {
            out.fixed_rows_mut::<3>(0)
                .copy_from(&path.jerk_time(s, sd, sdd, sddd));
        }
        SegmentMotion::Arm { path, .. } => {
            out.fixed_rows_mut::<6>(3)
                .copy_from(&path.jerk_time(s, sd, sdd, sddd));
        }
        SegmentMotion::Line { line, outward } => {
            // λ = 3s² − 2s³ (1 − that outwards) and its derivatives in t.
            let sign = if *outward { -1.0 } else { 1.0 };
            let lambda = |s: f64| 3.0 * s * s - 2.0 * s * s * s;
            let (l1, l2, l3) = (6.0 * s - 6.0 * s * s, 6.0 - 12.0 * s, -12.0);
            let l_d = sign * l1 * sd;
            let l_dd = sign * (l2 * sd * sd + l1 * sdd);
            let l_ddd = sign * (l3 * sd * sd * sd + 3.0 * l2 * sd * sdd + l1 * sddd);
            let at = if *outward { 1.0 - lambda(s) } else { lambda(s) };
            // q_λ and q_λλ: the joint rates and accelerations at λ̇ = 1, λ̈ = 0.
            let here = line.joint_state(model, data, at, 1.0, 0.0, q_prev)?;
            let h = LINE_FRACTION_STEP;
            let (lo, hi) = ((at - h).max(0.0), (at + h).min(1.0));
            let below = line.joint_state(model, data, lo, 1.0, 0.0, &here.q)?;
            let above = line.joint_state(model, data, hi, 1.0, 0.0, &here.q)?;
            let q_lll = (above.qdd - below.qdd) / (hi - lo);
            let jerk = q_lll * (l_d * l_d * l_d) + here.qdd * (3.0 * l_d * l_dd) + here.qd * l_ddd;
            out.fixed_rows_mut::<6>(3).copy_from(&jerk);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{QuarticPath, SegmentKind, TimeLaw, segment_state};
    use nalgebra::Vector3;

    /// The jerk from central differences of the segment's own accelerations in time.
    fn jerk_by_differences(
        model: &RobotModel,
        data: &mut RobotData,
        segment: &Segment,
        t: f64,
        q_prev: &Vector6<f64>,
    ) -> Coords {
        let h = 1e-5 * segment.time_law.duration_s();
        let a = segment_state(model, data, segment, t - h, q_prev)
            .unwrap()
            .2;
        let b = segment_state(model, data, segment, t + h, q_prev)
            .unwrap()
            .2;
        (b - a) / (2.0 * h)
    }

    fn close(a: &Coords, b: &Coords) -> bool {
        (a - b).abs().max() <= 1e-5 * (1.0 + b.abs().max())
    }

    #[test]
    fn the_jerk_of_platform_and_arm_moves_is_the_slope_of_their_acceleration() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let platform = Segment {
            task: 0,
            kind: SegmentKind::PlatformMove,
            motion: SegmentMotion::Platform {
                path: QuarticPath::with_shape(
                    Vector3::new(0.2, -0.4, 0.1),
                    Vector3::new(2.0, 1.1, -0.8),
                    Vector3::new(0.3, -0.2, 0.1),
                    -0.6,
                ),
                q: model.q_rest,
            },
            time_law: TimeLaw::smooth(3.1, 0.4),
        };
        let mut arm = platform;
        arm.kind = SegmentKind::ArmToTask;
        arm.motion = SegmentMotion::Arm {
            platform: Vector3::zeros(),
            path: QuarticPath::new(
                model.q_rest,
                model.q_rest + Vector6::new(0.8, -0.5, 0.6, 1.2, -0.9, 2.0),
                Vector6::repeat(0.3),
            ),
        };
        arm.time_law = TimeLaw::smooth(1.7, -0.8);
        for seg in [platform, arm] {
            let tf = seg.time_law.duration_s();
            for t in [0.01, 0.2, 0.5, 0.73, 0.99].map(|x| x * tf) {
                let j = segment_jerk(&model, &mut data, &seg, t, &model.q_rest).unwrap();
                let fd = jerk_by_differences(&model, &mut data, &seg, t, &model.q_rest);
                assert!(close(&j, &fd), "{:?} t = {t}: {j} vs {fd}", seg.kind);
            }
            // The smooth law leaves and reaches rest with zero jerk.
            let j0 = segment_jerk(&model, &mut data, &seg, 0.0, &model.q_rest).unwrap();
            let j1 = segment_jerk(&model, &mut data, &seg, tf, &model.q_rest).unwrap();
            assert!(j0.abs().max() < 1e-12 && j1.abs().max() < 1e-9, "{j0} {j1}");
        }
    }

    #[test]
    fn the_jerk_on_a_task_line_is_the_slope_of_its_joint_accelerations() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        // A task 0.55 m ahead of the arm base, 0.7 m high, approached horizontally over 0.1 m.
        let platform = Vector3::zeros();
        let base = crate::kinematics::world_from_base(&model, &platform)
            .translation
            .vector;
        let task = Vector3::new(base.x + 0.55, base.y, 0.7);
        let start = crate::math::Pose::from_parts(
            nalgebra::Translation3::from(task - Vector3::x() * 0.1),
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        );
        let sols = crate::kinematics::inverse_kinematics_world(&model, &platform, &start).unwrap();
        let s0 = sols.iter().find(|s| model.within_limits(&s.q)).unwrap();
        let line =
            crate::trajectory::TaskLine::new(&model, platform, &start, &task, s0.q, s0.branch);
        let segment = |outward| Segment {
            task: 0,
            kind: SegmentKind::TaskIn,
            motion: SegmentMotion::Line { line, outward },
            time_law: TimeLaw::smooth(1.3, 0.2),
        };
        // Walk a line from `hint` at its start to `t` so that the IK keeps its branch.
        let walk = |data: &mut RobotData, seg: &Segment, mut hint: Vector6<f64>, t: f64| {
            let mut walked = 0.0;
            while walked < t {
                walked = (walked + seg.time_law.duration_s() / 400.0).min(t);
                let q = segment_state(&model, data, seg, walked, &hint).unwrap().0;
                hint = Vector6::from_fn(|i, _| q[3 + i]);
            }
            hint
        };
        let inward = segment(false);
        let at_task = walk(&mut data, &inward, s0.q, inward.time_law.duration_s());
        for (seg, from) in [(inward, s0.q), (segment(true), at_task)] {
            let tf = seg.time_law.duration_s();
            for t in [0.05, 0.3, 0.5, 0.81, 0.95].map(|x| x * tf) {
                let hint = walk(&mut data, &seg, from, t);
                let j = segment_jerk(&model, &mut data, &seg, t, &hint).unwrap();
                let fd = jerk_by_differences(&model, &mut data, &seg, t, &hint);
                assert!(
                    (j - fd).abs().max() <= 1e-4 * (1.0 + fd.abs().max()),
                    "{:?} t = {t}: {j} vs {fd}",
                    seg.motion
                );
            }
        }
    }
}
