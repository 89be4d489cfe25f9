//! The sampled trajectory a plan hands to the fleet manager, one row per sample.
//! Platform quantities are in the world frame: pose `[x m, y m, θ rad]`, velocity
//! `[ẋ m/s, ẏ m/s, θ̇ rad/s]`, acceleration `[ẍ m/s², ÿ m/s², θ̈ rad/s²]`.

use crate::kinematics::forward_kinematics;
use crate::math::zyz_from_rotation;
use crate::robot::{RobotData, RobotModel};
use crate::trajectory::Sample;
use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// One sample of the whole-body motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct TrajectorySample {
    /// Index of the segment (0-based) the sample belongs to.
    pub segment: u32,
    /// Time since the start of the plan [s].
    pub time_s: f64,
    pub platform_pose_world: [f64; 3],
    pub platform_velocity_world: [f64; 3],
    pub platform_acceleration_world: [f64; 3],
    pub q_rad: [f64; 6],
    pub qd_rad_s: [f64; 6],
    pub qdd_rad_s2: [f64; 6],
    /// Electrical power drawn by the arm [W].
    pub power_arm_w: f64,
    /// Electrical power drawn by the platform [W].
    pub power_platform_w: f64,
}

/// The trajectory of a plan: joint names of the arm and samples in time order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct TrajectoryTable {
    /// Names of arm joints 1..6 (used in the ROS layout).
    pub joint_names: [String; 6],
    pub samples: Vec<TrajectorySample>,
}

/// Default arm joint names `joint_1..joint_6`.
pub fn default_joint_names() -> [String; 6] {
    std::array::from_fn(|i| format!("joint_{}", i + 1))
}

impl TrajectoryTable {
    pub fn new(samples: Vec<TrajectorySample>) -> Self {
        Self {
            joint_names: default_joint_names(),
            samples,
        }
    }

    /// The table of a plan's samples (the tool pose, derived by forward kinematics, is left
    /// out: [`TrajectoryTable::to_samples`] derives it again).
    pub fn from_samples(samples: &[Sample]) -> Self {
        let arr3 = |v: &Vector3<f64>| [v.x, v.y, v.z];
        let arr6 = |v: &Vector6<f64>| std::array::from_fn(|i| v[i]);
        TrajectoryTable::new(
            samples
                .iter()
                .map(|s| TrajectorySample {
                    segment: s.segment as u32,
                    time_s: s.t_s,
                    platform_pose_world: arr3(&s.platform),
                    platform_velocity_world: arr3(&s.platform_velocity),
                    platform_acceleration_world: arr3(&s.platform_acceleration),
                    q_rad: arr6(&s.q),
                    qd_rad_s: arr6(&s.qd),
                    qdd_rad_s2: arr6(&s.qdd),
                    power_arm_w: s.power_arm_w,
                    power_platform_w: s.power_platform_w,
                })
                .collect(),
        )
    }

    /// The plan's samples again, for the robot `model` the plan was made for: every stored
    /// field copied, the tool pose in the world computed by forward kinematics (3.6)–(3.9) as
    /// when the plan was sampled, so `to_samples(from_samples(s)) == s` bit for bit (how
    /// results stored as a table are read back into a plan).
    pub fn to_samples(&self, model: &RobotModel) -> Vec<Sample> {
        let mut data = RobotData::new(model);
        self.samples
            .iter()
            .map(|s| {
                let platform = Vector3::from(s.platform_pose_world);
                let q = Vector6::from(s.q_rad);
                forward_kinematics(model, &mut data, &platform, &q);
                let world_from_tool = data.world_from_frame[6];
                Sample {
                    t_s: s.time_s,
                    platform,
                    platform_velocity: Vector3::from(s.platform_velocity_world),
                    platform_acceleration: Vector3::from(s.platform_acceleration_world),
                    q,
                    qd: Vector6::from(s.qd_rad_s),
                    qdd: Vector6::from(s.qdd_rad_s2),
                    tool_position_m: world_from_tool.translation.vector,
                    tool_zyz_rad: zyz_from_rotation(world_from_tool.rotation.matrix()),
                    power_arm_w: s.power_arm_w,
                    power_platform_w: s.power_platform_w,
                    segment: s.segment as usize,
                }
            })
            .collect()
    }

    /// Duration of the whole trajectory [s] (0 when empty).
    pub fn duration_s(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => b.time_s - a.time_s,
            _ => 0.0,
        }
    }
}

#[cfg(test)]
pub(crate) fn sample_at(segment: u32, time_s: f64) -> TrajectorySample {
    TrajectorySample {
        segment,
        time_s,
        platform_pose_world: [time_s, 0.5 * time_s, 0.1],
        platform_velocity_world: [1.0, 0.5, 0.0],
        platform_acceleration_world: [0.0; 3],
        q_rad: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        qd_rad_s: [0.0; 6],
        qdd_rad_s2: [0.0; 6],
        power_arm_w: 10.0,
        power_platform_w: 20.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_duration_runs_from_the_first_to_the_last_sample() {
        let t = TrajectoryTable::new(vec![sample_at(0, 0.25), sample_at(0, 0.75)]);
        assert_eq!(t.duration_s(), 0.5);
        assert_eq!(TrajectoryTable::new(Vec::new()).duration_s(), 0.0);
    }

    #[test]
    fn a_plans_samples_come_back_bit_for_bit_from_its_table() {
        let text = include_str!("../../examples/thesis-case1.json");
        let job = crate::job::Job::from_json_str(text, &crate::job::JobLimits::default()).unwrap();
        let plan = crate::planning::plan_benchmark(&job).unwrap();
        let table = TrajectoryTable::from_samples(&plan.samples);
        assert_eq!(table.samples.len(), plan.samples.len());
        // The tool pose is recomputed by FK from the stored platform pose and joints.
        assert_eq!(table.to_samples(job.robot()), plan.samples);
    }

    #[test]
    fn the_table_round_trips_through_json() {
        let t = TrajectoryTable::new(vec![sample_at(0, 0.25)]);
        let text = serde_json::to_string(&t).unwrap();
        assert_eq!(serde_json::from_str::<TrajectoryTable>(&text).unwrap(), t);
    }
}
