//! The continuous form of a plan's motion: per segment its kind, start, duration, path
//! coefficients and time law, from which the state of the robot at any instant follows
//! (`docs/service.md`, "The continuous motion"). It is written from the planner's
//! [`Segment`]s and read back into the same segments bit for bit.

use super::{PROFILE_INTERVALS, SpeedProfile};
use super::{QuarticPath, Segment, SegmentKind, SegmentMotion, TaskLine, TimeLaw};
use crate::kinematics::IkBranch;
use crate::math::Pose;
use nalgebra::{Matrix3, Rotation3, SVector, Translation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// One segment of the continuous motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct MotionSegment {
    /// Index of the task (0-based) the segment serves.
    pub task: usize,
    pub kind: SegmentKind,
    /// Time from the start of the plan at which the segment starts [s]: the sum of the
    /// durations of the segments before it.
    pub start_s: f64,
    /// Duration of the segment [s] (the time law's).
    pub duration_s: f64,
    /// What moves, as a function of the path coordinate s ∈ [0, 1].
    pub path: MotionPath,
    /// The path coordinate as a function of the local time `t = t_plan − start_s`.
    pub time_law: TimeLawForm,
}

/// The coefficients of `q(s) = q0 + p3 s² + p4 s³ + p5 s⁴ + p6 (−s² + 4s³ − 5s⁴ + 2s⁵)`
/// (4.12), (4.20), one entry per coordinate: 3 for the platform `[x m, y m, θ rad]`, 6 for
/// the joints [rad].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct QuarticCoefficients {
    pub q0: Vec<f64>,
    pub p3: Vec<f64>,
    pub p4: Vec<f64>,
    pub p5: Vec<f64>,
    pub p6: Vec<f64>,
}

/// What moves during a segment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionPath {
    /// The platform pose `[x, y, θ]` in the world follows the quartic (4.9)–(4.12); the arm
    /// holds `q_rad`.
    Platform {
        quartic: QuarticCoefficients,
        #[cfg_attr(
            feature = "service",
            schema(value_type = [f64; 6], min_items = 6, max_items = 6)
        )]
        q_rad: Vector6<f64>,
    },
    /// The joints follow the quartic (4.20); the platform stands at `platform_pose_world`.
    Arm {
        #[cfg_attr(
            feature = "service",
            schema(value_type = [f64; 3], min_items = 3, max_items = 3)
        )]
        platform_pose_world: Vector3<f64>,
        quartic: QuarticCoefficients,
    },
    /// The tool runs along a straight line of the arm base frame 0 with constant orientation
    /// (4.21) while the platform stands at `platform_pose_world`: the tool pose at line
    /// fraction σ is `tool_start_in_base` translated by σ ℓ, `ℓ = tool_end_in_base_m −` its
    /// position, with σ(s) = 3s² − 2s³ inwards and 1 − σ(s) outwards; the joints follow by
    /// inverse kinematics on `branch` (from `q_start_rad` at σ = 0), their rates by
    /// `q̇ = J⁻¹ [σ̇ ℓ; 0]` and `q̈ = J⁻¹ ([σ̈ ℓ; 0] − J̇ q̇)`.
    Line {
        #[cfg_attr(
            feature = "service",
            schema(value_type = [f64; 3], min_items = 3, max_items = 3)
        )]
        platform_pose_world: Vector3<f64>,
        /// Tool pose at σ = 0 in frame 0, a homogeneous matrix, row-major `m[row][col]`.
        tool_start_in_base: [[f64; 4]; 4],
        /// Tool tip at σ = 1 (the task point) in frame 0 [m].
        tool_end_in_base_m: [f64; 3],
        /// Joint coordinates at σ = 0 [rad].
        #[cfg_attr(
            feature = "service",
            schema(value_type = [f64; 6], min_items = 6, max_items = 6)
        )]
        q_start_rad: Vector6<f64>,
        /// IK branch `[K1, K2, K3]`, each ±1, followed along the line.
        #[cfg_attr(
            feature = "service",
            schema(value_type = [i8; 3], min_items = 3, max_items = 3)
        )]
        branch: IkBranch,
        /// `false`: from σ = 0 to σ = 1 (task in); `true`: back (task out).
        outward: bool,
    },
}

/// The time law `s(t)` on `[0, duration_s]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimeLawForm {
    /// `s = b2 t + b3 t²`, `ṡ = b2 + 2 b3 t`, `s̈ = 2 b3` (4.22)–(4.25).
    Quadratic {
        duration_s: f64,
        b2_per_s: f64,
        b3_per_s2: f64,
    },
    /// Squared path speeds `x_i = ṡ²` at `s_i = i/100` (101 values) reached at the knot
    /// times `t_i`; on interval i the path acceleration is constant, `u_i = 50 (x_{i+1} −
    /// x_i)`, so for `t_i ≤ t < t_{i+1}`: `s = s_i + √x_i τ + ½ u_i τ²`, `ṡ = √x_i + u_i τ`,
    /// `s̈ = u_i` with `τ = t − t_i`.
    Profile {
        speed_squared_per_s2: Vec<f64>,
        knot_times_s: Vec<f64>,
    },
    /// The smooth law of jerk-limited robots: with `τ = t / duration_s`,
    /// `σ = 3τ² − 2τ³` and `f = fraction` (in [−1, 1]), `s = (1 − f) σ + f σ²`; ṡ, s̈ and
    /// s⃛ are its derivatives in t. It leaves and reaches rest with ṡ = 0.
    Smooth { duration_s: f64, fraction: f64 },
}

/// Why a continuous form cannot be read back into segments.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionFormError {
    #[error("motion[{segment}].{field}: {rule}")]
    Invalid {
        segment: usize,
        field: &'static str,
        rule: String,
    },
}

fn quartic_of<const N: usize>(path: &QuarticPath<N>) -> QuarticCoefficients {
    let [q0, p3, p4, p5, p6] = path.coefficients().map(|c| c.iter().copied().collect());
    QuarticCoefficients { q0, p3, p4, p5, p6 }
}

fn matrix_of(pose: &Pose) -> [[f64; 4]; 4] {
    let h = pose.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| h[(r, c)]))
}

fn time_law_of(law: &TimeLaw) -> TimeLawForm {
    if let Some((duration_s, fraction)) = law.smooth_parts() {
        return TimeLawForm::Smooth {
            duration_s,
            fraction,
        };
    }
    match (law.quadratic_parts(), law.speed_profile()) {
        (Some((duration_s, b2_per_s, b3_per_s2)), _) => TimeLawForm::Quadratic {
            duration_s,
            b2_per_s,
            b3_per_s2,
        },
        (None, Some(p)) => TimeLawForm::Profile {
            speed_squared_per_s2: p.speeds_squared().to_vec(),
            knot_times_s: p.knot_times_s().to_vec(),
        },
        (None, None) => unreachable!("a time law is quadratic, a profile or smooth"),
    }
}

impl MotionSegment {
    /// The continuous form of `segment`, starting at plan time `start_s`.
    pub fn of(segment: &Segment, start_s: f64) -> Self {
        let path = match &segment.motion {
            SegmentMotion::Platform { path, q } => MotionPath::Platform {
                quartic: quartic_of(path),
                q_rad: *q,
            },
            SegmentMotion::Arm { platform, path } => MotionPath::Arm {
                platform_pose_world: *platform,
                quartic: quartic_of(path),
            },
            SegmentMotion::Line { line, outward } => MotionPath::Line {
                platform_pose_world: line.platform,
                tool_start_in_base: matrix_of(&line.base_from_start),
                tool_end_in_base_m: line.end_in_base.into(),
                q_start_rad: line.q_start,
                branch: line.branch,
                outward: *outward,
            },
        };
        MotionSegment {
            task: segment.task,
            kind: segment.kind,
            start_s,
            duration_s: segment.time_law.duration_s(),
            path,
            time_law: time_law_of(&segment.time_law),
        }
    }

    /// The segment this form describes; `index` names it in errors.
    pub fn segment(&self, index: usize) -> Result<Segment, MotionFormError> {
        let bad = |field: &'static str, rule: String| MotionFormError::Invalid {
            segment: index,
            field,
            rule,
        };
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return Err(bad("start_s", "must be finite and ≥ 0".into()));
        }
        let motion = match &self.path {
            MotionPath::Platform { quartic, q_rad } => SegmentMotion::Platform {
                path: quartic_path(quartic).map_err(|r| bad("path.quartic", r))?,
                q: finite(q_rad).ok_or_else(|| bad("path.q_rad", "must be finite".into()))?,
            },
            MotionPath::Arm {
                platform_pose_world,
                quartic,
            } => SegmentMotion::Arm {
                platform: finite(platform_pose_world)
                    .ok_or_else(|| bad("path.platform_pose_world", "must be finite".into()))?,
                path: quartic_path(quartic).map_err(|r| bad("path.quartic", r))?,
            },
            MotionPath::Line {
                platform_pose_world,
                tool_start_in_base,
                tool_end_in_base_m,
                q_start_rad,
                branch,
                outward,
            } => {
                let all_finite = platform_pose_world.iter().all(|v| v.is_finite())
                    && tool_end_in_base_m.iter().all(|v| v.is_finite())
                    && q_start_rad.iter().all(|v| v.is_finite());
                if !all_finite {
                    return Err(bad("path", "every number must be finite".into()));
                }
                if branch.iter().any(|k| k.abs() != 1) {
                    return Err(bad(
                        "path.branch",
                        "each of K1, K2, K3 must be +1 or -1".into(),
                    ));
                }
                let start = pose_of(tool_start_in_base).ok_or_else(|| {
                    bad(
                        "path.tool_start_in_base",
                        "must be a finite homogeneous matrix with last row [0, 0, 0, 1]".into(),
                    )
                })?;
                SegmentMotion::Line {
                    line: TaskLine {
                        platform: *platform_pose_world,
                        base_from_start: start,
                        end_in_base: Vector3::from(*tool_end_in_base_m),
                        branch: *branch,
                        q_start: *q_start_rad,
                    },
                    outward: *outward,
                }
            }
        };
        let time_law = law_of(&self.time_law).map_err(|r| bad("time_law", r))?;
        if time_law.duration_s() != self.duration_s {
            return Err(bad(
                "duration_s",
                format!(
                    "must equal the time law's duration, {} s",
                    time_law.duration_s()
                ),
            ));
        }
        Ok(Segment {
            task: self.task,
            kind: self.kind,
            motion,
            time_law,
        })
    }
}

/// The continuous form of `segments` run one after the other from plan time 0.
pub fn motion_of(segments: &[Segment]) -> Vec<MotionSegment> {
    let mut start_s = 0.0;
    segments
        .iter()
        .map(|segment| {
            let form = MotionSegment::of(segment, start_s);
            start_s += segment.time_law.duration_s();
            form
        })
        .collect()
}

fn finite<const N: usize>(v: &SVector<f64, N>) -> Option<SVector<f64, N>> {
    v.iter().all(|x| x.is_finite()).then_some(*v)
}

fn quartic_path<const N: usize>(c: &QuarticCoefficients) -> Result<QuarticPath<N>, String> {
    let vector = |v: &[f64]| -> Result<SVector<f64, N>, String> {
        if v.len() != N || !v.iter().all(|x| x.is_finite()) {
            return Err(format!("each coefficient must be {N} finite numbers"));
        }
        Ok(SVector::from_column_slice(v))
    };
    Ok(QuarticPath::from_coefficients([
        vector(&c.q0)?,
        vector(&c.p3)?,
        vector(&c.p4)?,
        vector(&c.p5)?,
        vector(&c.p6)?,
    ]))
}

fn pose_of(m: &[[f64; 4]; 4]) -> Option<Pose> {
    let finite = m.iter().flatten().all(|v| v.is_finite());
    if !finite || m[3] != [0.0, 0.0, 0.0, 1.0] {
        return None;
    }
    let rotation = Matrix3::from_fn(|r, c| m[r][c]);
    Some(Pose::from_parts(
        Translation3::new(m[0][3], m[1][3], m[2][3]),
        Rotation3::from_matrix_unchecked(rotation),
    ))
}

fn law_of(form: &TimeLawForm) -> Result<TimeLaw, String> {
    match form {
        TimeLawForm::Quadratic {
            duration_s,
            b2_per_s,
            b3_per_s2,
        } => TimeLaw::from_quadratic_parts(*duration_s, *b2_per_s, *b3_per_s2)
            .ok_or_else(|| "needs finite coefficients and a positive duration".into()),
        TimeLawForm::Profile {
            speed_squared_per_s2,
            knot_times_s,
        } => {
            let n = PROFILE_INTERVALS + 1;
            let x: [f64; PROFILE_INTERVALS + 1] = speed_squared_per_s2
                .as_slice()
                .try_into()
                .map_err(|_| format!("speed_squared_per_s2 must have {n} values"))?;
            let t: [f64; PROFILE_INTERVALS + 1] = knot_times_s
                .as_slice()
                .try_into()
                .map_err(|_| format!("knot_times_s must have {n} values"))?;
            SpeedProfile::from_parts(x, t)
                .map(TimeLaw::profile)
                .ok_or_else(|| {
                    "needs finite squared speeds ≥ 0 and knot times rising from 0".into()
                })
        }
        TimeLawForm::Smooth {
            duration_s,
            fraction,
        } => {
            let valid =
                *duration_s > 0.0 && duration_s.is_finite() && (-1.0..=1.0).contains(fraction);
            valid
                .then(|| TimeLaw::smooth(*duration_s, *fraction))
                .ok_or_else(|| "needs a positive duration and a fraction in [−1, 1]".into())
        }
    }
}

#[cfg(test)]
#[path = "motion_tests.rs"]
mod tests;
