//! Renderings of a [`TrajectoryTable`] for download: JSON (the table itself), CSV (header row,
//! SI units) and the ROS `trajectory_msgs/JointTrajectory` field layout.

use super::trajectory::{TrajectorySample, TrajectoryTable};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write;

/// A download format of the trajectory endpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryFormat {
    Json,
    Csv,
    Ros,
}

impl TrajectoryFormat {
    /// Media type of the rendering.
    pub fn content_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::Csv => "text/csv; charset=utf-8",
            Self::Ros => ROS_MEDIA_TYPE,
        }
    }

    /// Name of the rendering in caches: `trajectory.json`, `trajectory.csv`, `trajectory.ros`.
    pub fn cache_name(self) -> &'static str {
        match self {
            Self::Json => "trajectory.json",
            Self::Csv => "trajectory.csv",
            Self::Ros => "trajectory.ros",
        }
    }

    /// A plan's samples in this format.
    pub fn render(self, samples: &[crate::trajectory::Sample]) -> Vec<u8> {
        render(&TrajectoryTable::from_samples(samples), self)
    }

    /// The `?format=` names: `json`, `csv`, `ros`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "json" => Some(Self::Json),
            "csv" => Some(Self::Csv),
            "ros" => Some(Self::Ros),
            _ => None,
        }
    }
}

/// Media type asking for the ROS layout in `Accept`.
pub const ROS_MEDIA_TYPE: &str = "application/vnd.ros.joint-trajectory+json";

/// Column names of the CSV rendering, units in the names.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = ["segment", "time_s"].map(String::from).to_vec();
    h.extend(["platform_x_m", "platform_y_m", "platform_theta_rad"].map(String::from));
    h.extend(["platform_vx_m_s", "platform_vy_m_s", "platform_omega_rad_s"].map(String::from));
    h.extend(
        [
            "platform_ax_m_s2",
            "platform_ay_m_s2",
            "platform_alpha_rad_s2",
        ]
        .map(String::from),
    );
    for (prefix, unit) in [("q", "rad"), ("qd", "rad_s"), ("qdd", "rad_s2")] {
        h.extend((1..=6).map(|j| format!("{prefix}{j}_{unit}")));
    }
    h.extend(["power_arm_w", "power_platform_w"].map(String::from));
    h
}

fn csv_row(s: &TrajectorySample, out: &mut String) {
    let _ = write!(out, "{},{}", s.segment, s.time_s);
    let groups: [&[f64]; 6] = [
        &s.platform_pose_world,
        &s.platform_velocity_world,
        &s.platform_acceleration_world,
        &s.q_rad,
        &s.qd_rad_s,
        &s.qdd_rad_s2,
    ];
    for v in groups.iter().flat_map(|g| g.iter()) {
        // `+ 0.0` turns -0 into 0.
        let _ = write!(out, ",{}", v + 0.0);
    }
    let _ = writeln!(out, ",{},{}", s.power_arm_w, s.power_platform_w);
}

/// Render `table` in `format`. Numbers use Rust's shortest round-trip formatting.
pub fn render(table: &TrajectoryTable, format: TrajectoryFormat) -> Vec<u8> {
    match format {
        TrajectoryFormat::Json => serde_json::to_vec(table).expect("a table serialises"),
        TrajectoryFormat::Csv => {
            let mut out = csv_header().join(",");
            out.push('\n');
            for s in &table.samples {
                csv_row(s, &mut out);
            }
            out.into_bytes()
        }
        TrajectoryFormat::Ros => serde_json::to_vec(&ros_layout(table)).expect("json"),
    }
}

/// ROS 2 `builtin_interfaces/Duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct RosDuration {
    /// Whole seconds.
    pub sec: i64,
    /// Nanoseconds beyond `sec`.
    #[cfg_attr(feature = "service", schema(maximum = 999_999_999))]
    pub nanosec: u32,
}

/// `std_msgs/Header`: the time stamp (0: the plan's start) and the frame of the positions.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema), schema(as = RosHeader))]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub stamp: RosDuration,
    /// `world` (the job's world frame).
    pub frame_id: String,
}

/// `trajectory_msgs/JointTrajectoryPoint`: one sample, SI units (m or rad, per second, per
/// second squared).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct JointTrajectoryPoint {
    pub positions: Vec<f64>,
    pub velocities: Vec<f64>,
    pub accelerations: Vec<f64>,
    /// Always empty.
    pub effort: Vec<f64>,
    /// Time of the sample since the plan's start.
    pub time_from_start: RosDuration,
}

/// `trajectory_msgs/JointTrajectory`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct JointTrajectory {
    pub header: Header,
    /// Names of the joints, in the order of each point's values.
    pub joint_names: Vec<String>,
    pub points: Vec<JointTrajectoryPoint>,
}

/// The ROS layout of a trajectory: the arm joints `joint_1..joint_6`, and the platform
/// coordinates `platform_x`, `platform_y`, `platform_theta` in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct RosTrajectory {
    pub arm: JointTrajectory,
    pub platform: JointTrajectory,
}

/// ROS 2 `builtin_interfaces/Duration` of `t_s` seconds.
fn ros_duration(t_s: f64) -> RosDuration {
    let sec = t_s.floor();
    let nanosec = ((t_s - sec) * 1e9).round().min(999_999_999.0);
    RosDuration {
        sec: sec as i64,
        nanosec: nanosec as u32,
    }
}

fn joint_trajectory<'a>(
    names: Vec<String>,
    samples: &'a [TrajectorySample],
    pick: impl Fn(&'a TrajectorySample) -> (&'a [f64], &'a [f64], &'a [f64]),
) -> JointTrajectory {
    let points = samples
        .iter()
        .map(|s| {
            let (p, v, a) = pick(s);
            JointTrajectoryPoint {
                positions: p.to_vec(),
                velocities: v.to_vec(),
                accelerations: a.to_vec(),
                effort: Vec::new(),
                time_from_start: ros_duration(s.time_s),
            }
        })
        .collect();
    JointTrajectory {
        header: Header {
            stamp: RosDuration { sec: 0, nanosec: 0 },
            frame_id: "world".into(),
        },
        joint_names: names,
        points,
    }
}

/// `{"arm": JointTrajectory, "platform": JointTrajectory}` (see [`RosTrajectory`]) as JSON.
pub fn ros_layout(table: &TrajectoryTable) -> Value {
    let arm = joint_trajectory(table.joint_names.to_vec(), &table.samples, |s| {
        (&s.q_rad, &s.qd_rad_s, &s.qdd_rad_s2)
    });
    let platform_names = ["platform_x", "platform_y", "platform_theta"].map(String::from);
    let platform = joint_trajectory(platform_names.to_vec(), &table.samples, |s| {
        (
            &s.platform_pose_world,
            &s.platform_velocity_world,
            &s.platform_acceleration_world,
        )
    });
    serde_json::to_value(RosTrajectory { arm, platform }).expect("a ROS layout is JSON")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::trajectory::sample_at;

    fn table() -> TrajectoryTable {
        TrajectoryTable::new(vec![sample_at(0, 0.0), sample_at(1, 1.25)])
    }

    #[test]
    fn csv_has_a_header_and_one_row_per_sample_of_equal_width() {
        let text = String::from_utf8(render(&table(), TrajectoryFormat::Csv)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].split(',').count(), 31);
        assert!(lines[0].starts_with("segment,time_s,platform_x_m"));
        for row in &lines[1..] {
            assert_eq!(row.split(',').count(), 31);
        }
        assert!(lines[2].starts_with("1,1.25,1.25,0.625,0.1,"));
    }

    #[test]
    fn ros_time_from_start_splits_seconds_and_nanoseconds() {
        assert_eq!(
            ros_duration(1.25),
            RosDuration {
                sec: 1,
                nanosec: 250_000_000
            }
        );
        let ros = ros_layout(&table());
        assert_eq!(ros["arm"]["joint_names"][5], "joint_6");
        assert_eq!(ros["arm"]["points"][1]["positions"][2], 0.3);
        assert_eq!(ros["platform"]["points"][1]["positions"][0], 1.25);
        assert_eq!(ros["platform"]["points"][1]["time_from_start"]["sec"], 1);
    }

    #[test]
    fn format_names_are_recognised() {
        assert_eq!(
            TrajectoryFormat::from_name("csv"),
            Some(TrajectoryFormat::Csv)
        );
        assert_eq!(TrajectoryFormat::from_name("xml"), None);
    }
}
