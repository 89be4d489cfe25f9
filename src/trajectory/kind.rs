//! The kinds of segment of a task.

use serde::{Deserialize, Serialize};

/// The five kinds of segment per task (4.4.1): `platform_move` (the platform drives to the
/// task's stop), `arm_to_task` (the arm moves to the task start), `task_in` and `task_out`
/// (the tool on the straight task line, inwards and back out), `arm_to_rest` (the arm back
/// to its rest pose).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    PlatformMove,
    ArmToTask,
    TaskIn,
    TaskOut,
    ArmToRest,
}

impl std::fmt::Display for SegmentKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SegmentKind::PlatformMove => "platform move",
            SegmentKind::ArmToTask => "arm to task",
            SegmentKind::TaskIn => "task in",
            SegmentKind::TaskOut => "task out",
            SegmentKind::ArmToRest => "arm to rest",
        })
    }
}
