//! Cheap energy estimates of a platform path and of the arm's moves at a stop, with the
//! thesis' initial time law (linear s(t), the durations of (4.29)–(4.31)), from a few samples
//! of the Newton–Euler model: what stage 1 (`Stage1Cost::Energy`) and the task sequencing rank
//! candidates by. No reported number comes from them.

use crate::robot::{RobotData, RobotModel};
use crate::trajectory::{
    MIN_MOVE_DURATION_S, QuarticPath, Segment, SegmentKind, SegmentMotion, TimeLaw,
    arm_move_duration_s, platform_move_duration_s, segment_energy_estimate,
};
use nalgebra::{Vector3, Vector6};

/// Samples of each estimate.
pub const ESTIMATE_SAMPLES: usize = 41;

/// Estimated energy of the platform path `path` (arm at rest) in the rule's duration [J];
/// `None` when it cannot be computed.
pub fn platform_path_energy_j(
    model: &RobotModel,
    a_max: f64,
    path: &QuarticPath<3>,
    data: &mut RobotData,
) -> Option<f64> {
    let (from, to) = (path.eval(0.0).0, path.eval(1.0).0);
    let tf = platform_move_duration_s(model, &from, &to, a_max);
    if tf <= MIN_MOVE_DURATION_S {
        return Some(0.0);
    }
    let seg = Segment {
        task: 0,
        kind: SegmentKind::PlatformMove,
        motion: SegmentMotion::Platform {
            path: *path,
            q: model.q_rest,
        },
        time_law: TimeLaw::for_limits(&model.limits, tf, 0.0),
    };
    segment_energy_estimate(model, data, &seg, ESTIMATE_SAMPLES, &model.q_rest)
        .ok()
        .map(|x| x.total_j())
        .filter(|e| e.is_finite())
}

/// Estimated energy of the arm's moves from rest to the task start `q_start` and back, the
/// platform at `stop`, in the rule's durations [J]; `None` when it cannot be computed.
pub fn arm_moves_energy_j(
    model: &RobotModel,
    a_max: f64,
    task: usize,
    stop: &Vector3<f64>,
    q_start: &Vector6<f64>,
    data: &mut RobotData,
) -> Option<f64> {
    let tf = arm_move_duration_s(model, &model.q_rest, q_start, a_max);
    let mut e = 0.0;
    for (from, to) in [(model.q_rest, *q_start), (*q_start, model.q_rest)] {
        let seg = Segment {
            task,
            kind: SegmentKind::ArmToTask,
            motion: SegmentMotion::Arm {
                platform: *stop,
                path: QuarticPath::new(from, to, Vector6::zeros()),
            },
            time_law: TimeLaw::for_limits(&model.limits, tf, 0.0),
        };
        e += segment_energy_estimate(model, data, &seg, ESTIMATE_SAMPLES, &from)
            .ok()?
            .total_j();
    }
    e.is_finite().then_some(e)
}
