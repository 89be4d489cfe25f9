//! The mmplan-specific actions of an order: the arm's joint trajectory at a stop, and the
//! timed platform pose along an edge (a NURBS carries the geometry only).
//!
//! Parameter values use only the types the 2.0.0 schema allows (number, string, array):
//! times are seconds from the start of the segment, positions radians, velocities rad/s,
//! one row per sample.

use super::vda5050::{Action, ActionParameter, BlockingType, ParameterValue};
use crate::trajectory::{Sample, SegmentKind, SegmentSummary};

/// actionType of an arm motion at a node.
pub const ARM_TRAJECTORY_ACTION: &str = "mmplan.armTrajectory";
/// actionType of the timed platform motion on an edge.
pub const PLATFORM_TRAJECTORY_ACTION: &str = "mmplan.platformTrajectory";
/// Joint names: q1..q6 of the DH chain, base to wrist.
pub const JOINT_NAMES: [&str; 6] = ["q1", "q2", "q3", "q4", "q5", "q6"];

/// The snake_case name of a segment kind, as plans write it.
pub fn kind_name(kind: SegmentKind) -> &'static str {
    match kind {
        SegmentKind::PlatformMove => "platform_move",
        SegmentKind::ArmToTask => "arm_to_task",
        SegmentKind::TaskIn => "task_in",
        SegmentKind::TaskOut => "task_out",
        SegmentKind::ArmToRest => "arm_to_rest",
    }
}

fn times(samples: &[Sample]) -> Vec<f64> {
    let t0 = samples[0].t_s;
    samples.iter().map(|s| s.t_s - t0).collect()
}

/// One HARD-blocking action carrying the joint trajectory of arm segment `segment`.
pub fn arm_action(
    order_id: &str,
    segment: usize,
    seg: &SegmentSummary,
    samples: &[Sample],
) -> Action {
    let kind = kind_name(seg.kind);
    let rows = |f: fn(&Sample) -> &nalgebra::Vector6<f64>| {
        samples
            .iter()
            .map(|s| f(s).iter().copied().collect())
            .collect()
    };
    Action {
        action_type: ARM_TRAJECTORY_ACTION.to_string(),
        action_id: format!("{order_id}-s{segment}"),
        action_description: Some(format!("{kind} of task {}", seg.task)),
        blocking_type: BlockingType::Hard,
        action_parameters: vec![
            ActionParameter::new("segmentKind", ParameterValue::String(kind.to_string())),
            ActionParameter::new("task", ParameterValue::Integer(seg.task as u64)),
            ActionParameter::new("duration", ParameterValue::Number(seg.duration_s)),
            ActionParameter::new(
                "jointNames",
                ParameterValue::Strings(JOINT_NAMES.iter().map(|n| n.to_string()).collect()),
            ),
            ActionParameter::new("timeFromStart", ParameterValue::Numbers(times(samples))),
            ActionParameter::new("positions", ParameterValue::Rows(rows(|s| &s.q))),
            ActionParameter::new("velocities", ParameterValue::Rows(rows(|s| &s.qd))),
        ],
    }
}

/// A NONE-blocking action on an edge with the platform pose `[x m, y m, θ rad]` and rate over
/// time; θ starts in (−π, π] and stays continuous along the edge.
pub fn platform_action(order_id: &str, segment: usize, samples: &[Sample]) -> Action {
    let theta0 = samples[0].platform.z;
    let shift = crate::math::wrap_pi(theta0) - theta0;
    let poses = samples
        .iter()
        .map(|s| vec![s.platform.x, s.platform.y, s.platform.z + shift])
        .collect();
    let rates = samples
        .iter()
        .map(|s| s.platform_velocity.iter().copied().collect())
        .collect();
    Action {
        action_type: PLATFORM_TRAJECTORY_ACTION.to_string(),
        action_id: format!("{order_id}-s{segment}"),
        action_description: Some("timed platform pose along the edge".to_string()),
        blocking_type: BlockingType::None,
        action_parameters: vec![
            ActionParameter::new("timeFromStart", ParameterValue::Numbers(times(samples))),
            ActionParameter::new("poses", ParameterValue::Rows(poses)),
            ActionParameter::new("velocities", ParameterValue::Rows(rates)),
        ],
    }
}
