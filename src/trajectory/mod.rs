//! Paths, time laws and durations (4.9)–(4.12), (4.20)–(4.31), the five segment kinds of a
//! task (4.4.1), their continuous form, and the sampled trajectory with its power and energy.

mod duration;
mod jerk;
mod kind;
mod line_table;
mod motion;
mod path;
mod sample;
mod segment;
mod task_line;
mod time_law;

pub use duration::{
    MIN_MOVE_DURATION_S, arm_move_duration_s, platform_move_duration_s, rest_to_rest_duration_s,
    task_line_duration_s,
};
pub use jerk::segment_jerk;
pub use kind::SegmentKind;
pub use line_table::{LINE_TABLE_INTERVALS, LineTable};
pub use motion::{
    MotionFormError, MotionPath, MotionSegment, QuarticCoefficients, TimeLawForm, motion_of,
};
pub use path::QuarticPath;
pub use sample::{Sample, SegmentSummary};
pub use segment::{
    SampleState, Segment, SegmentMotion, SegmentStart, sample_segment, segment_energy,
    segment_energy_estimate, segment_energy_with, segment_scaled_energy, segment_state,
    segment_state_with, walk_segment, walk_segment_with,
};
pub use task_line::{JointMotion, TaskLine, TaskLineError};
pub use time_law::{PROFILE_INTERVALS, RateRanges, SmoothLaw, SpeedProfile, TimeLaw};
