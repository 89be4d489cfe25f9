//! The checks a plan passes, each with the unit of the amount it reports.

use serde::{Deserialize, Serialize};

/// The checks of the feasibility pass, each with the unit of its amount: `joint_limits`
/// (excess of q beyond its limits, rad), `singularity` (shortfall of σ_min(J) below the margin
/// on a task line, unitless), `tipping` (shortfall of the least-loaded wheel edge below the
/// tipping margin, N), `platform_collision` (penetration of the platform into walls or
/// obstacles, m), `arm_collision` (penetration of an arm link into walls, obstacles, the floor
/// or the platform, m), `clearance` (shortfall of the certified robot–world distance below
/// `planner.clearance_m`, m), `task_line` (distance of the tool from its straight task line,
/// or its orientation error, m or rad), `platform_speed` (m/s), `platform_acceleration`
/// (m/s²), `platform_yaw_rate` (rad/s), `platform_yaw_acceleration` (rad/s²),
/// `joint_velocity` (rad/s) and `joint_torque` (N·m): excess over the robot's limit;
/// `continuity` (rad/s² or m/s²): a speed change between two consecutive samples of a segment
/// that the accelerations of the motion at them do not explain; where the robot states a
/// jerk limit, `platform_jerk` (m/s³) and `joint_jerk` (rad/s³): excess over the limit, and
/// `acceleration_step` (rad/s² or m/s²): a jump of an acceleration (at a segment end, the
/// plan's start or end, or a speed profile's knot).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = FeasibilityCheck))]
#[serde(rename_all = "snake_case")]
pub enum Check {
    /// Excess of q beyond its limits [rad].
    JointLimits,
    /// Shortfall of σ_min(J) below the margin on a task line [-].
    Singularity,
    /// Shortfall of the least-loaded wheel edge below the tipping margin [N].
    Tipping,
    /// Penetration of the platform into walls or obstacles [m].
    PlatformCollision,
    /// Penetration of an arm link into walls, obstacles, the floor or the platform [m].
    ArmCollision,
    /// Shortfall of the certified robot–world distance over continuous time below
    /// `planner.clearance_m` [m].
    Clearance,
    /// Distance of the tool from its straight task line, or its orientation error [m, rad].
    TaskLine,
    /// Excess of the platform speed |(ẋ, ẏ)| over the robot's limit [m/s].
    PlatformSpeed,
    /// Excess of the platform acceleration |(ẍ, ÿ)| over the robot's limit [m/s²].
    PlatformAcceleration,
    /// Excess of the yaw rate |θ̇| over the robot's limit [rad/s].
    PlatformYawRate,
    /// Excess of the yaw acceleration |θ̈| over the robot's limit [rad/s²].
    PlatformYawAcceleration,
    /// Excess of a joint rate |q̇_i| over the robot's limit [rad/s].
    JointVelocity,
    /// Excess of a joint torque |τ_i| (Newton–Euler, (4.33)) over the robot's limit [N·m].
    JointTorque,
    /// A near-instant speed change between two consecutive samples of a segment: the excess
    /// of the mean acceleration `|Δq̇| / Δt` of a joint or platform coordinate over what its
    /// accelerations at the two samples allow ([`CONTINUITY_FACTOR`] times the larger, plus
    /// [`CONTINUITY_FLOOR`]) [rad/s² for joints and yaw, m/s² for x and y].
    Continuity,
    /// Excess of the platform jerk |(x⃛, y⃛)| over the robot's limit [m/s³].
    PlatformJerk,
    /// Excess of a joint jerk |q⃛_i| over the robot's limit [rad/s³].
    JointJerk,
    /// Where the robot states a jerk limit, the largest jump of a joint or platform
    /// acceleration: at a segment end (the robot is at rest before the plan and after it) or
    /// within a law whose path acceleration steps [rad/s² for joints and yaw, m/s² for x, y].
    AccelerationStep,
}

impl Check {
    pub fn unit(&self) -> &'static str {
        match self {
            Check::JointLimits => "rad",
            Check::Singularity => "",
            Check::Tipping => "N",
            Check::PlatformCollision | Check::ArmCollision | Check::Clearance | Check::TaskLine => {
                "m"
            }
            Check::PlatformSpeed => "m/s",
            Check::PlatformAcceleration => "m/s²",
            Check::PlatformYawRate | Check::JointVelocity => "rad/s",
            Check::PlatformYawAcceleration => "rad/s²",
            Check::JointTorque => "N·m",
            Check::Continuity | Check::AccelerationStep => "rad/s² or m/s²",
            Check::PlatformJerk => "m/s³",
            Check::JointJerk => "rad/s³",
        }
    }

    /// The check in words, as a plant engineer reads it.
    pub fn name(&self) -> &'static str {
        match self {
            Check::JointLimits => "joint limit",
            Check::Singularity => "singularity margin",
            Check::Tipping => "tipping margin",
            Check::PlatformCollision => "platform collision",
            Check::ArmCollision => "arm collision",
            Check::Clearance => "clearance",
            Check::TaskLine => "straight task line",
            Check::PlatformSpeed => "platform speed limit",
            Check::PlatformAcceleration => "platform acceleration limit",
            Check::PlatformYawRate => "platform yaw rate limit",
            Check::PlatformYawAcceleration => "platform yaw acceleration limit",
            Check::JointVelocity => "joint velocity limit",
            Check::JointTorque => "joint torque limit",
            Check::Continuity => "continuity of the speeds",
            Check::PlatformJerk => "platform jerk limit",
            Check::JointJerk => "joint jerk limit",
            Check::AccelerationStep => "continuity of the accelerations",
        }
    }
}

/// How many times the larger of the accelerations at two consecutive samples the mean
/// acceleration between them may be before [`Check::Continuity`] fails (unless the segment's
/// samples show a larger acceleration elsewhere): the mean of q̈ over the interval is at
/// most its largest value there, which on a motion resolved by its samples is close to the
/// larger end value.
pub const CONTINUITY_FACTOR: f64 = 2.0;
/// Mean acceleration between two samples that [`Check::Continuity`] always accepts
/// [rad/s², m/s²].
pub const CONTINUITY_FLOOR: f64 = 0.05;
