//! The arm configuration at a platform stop: the IK solution at the task start pose from
//! which the whole task line can be followed within the joint limits, away from
//! singularities and without collisions (4.3.2, "Infeasibility of the task motion").

use crate::collision::{Clearance, CollisionWorld, Object};
use crate::job::Task;
use crate::kinematics::{
    IkBranch, IkError, forward_kinematics, inverse_kinematics_world, min_singular_value,
};
use crate::math::wrap_pi;
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use crate::trajectory::{TaskLine, TaskLineError};
use nalgebra::{Vector3, Vector6};

/// The chosen start configuration of a task and its task line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskConfiguration {
    pub q_start: Vector6<f64>,
    pub branch: IkBranch,
    pub line: TaskLine,
}

/// Why no arm configuration at a stop can perform the task; the variants are ordered from
/// worst to mildest and carry how far the best candidate missed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TaskConfigurationError {
    #[error("task start pose unreachable from this stop ({residual_m:.3} m beyond reach)")]
    Unreachable { residual_m: f64 },
    /// How far the best branch comes beyond the joint limits less [`LINE_LIMIT_MARGIN_RAD`].
    #[error(
        "every IK branch leaves the joint limits (less a {LINE_LIMIT_MARGIN_RAD} rad margin) along the task line (best by {excess_rad:.3} rad)"
    )]
    JointLimits { excess_rad: f64 },
    #[error(
        "every IK branch comes within the singularity margin along the task line (best σ_min {sigma_min:.4})"
    )]
    Singular { sigma_min: f64 },
    #[error("{}", describe_collision(*shortfall_m, object))]
    Collision {
        /// How far the best branch's arm comes within the required clearance of the world
        /// along the line (its penetration plus the clearance) [m].
        shortfall_m: f64,
        /// What it comes closest to.
        object: Option<Object>,
    },
}

fn describe_collision(shortfall_m: f64, object: &Option<Object>) -> String {
    let what = object.map_or_else(|| "the world".to_string(), |o| o.to_string());
    format!(
        "every IK branch brings the arm within the clearance of {what} along the task line \
         (best short by {shortfall_m:.3} m)"
    )
}

/// The margins a task line must keep: the singularity margin on σ_min(J) and the clearance
/// from the world [m] (`planner.singularity_margin`, `planner.clearance_m`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskMargins {
    pub singularity: f64,
    pub clearance_m: f64,
}

impl TaskMargins {
    /// The job's singularity margin and required clearance ([`crate::job::Job::required_clearance_m`]).
    pub fn of(job: &crate::job::Job) -> Self {
        TaskMargins {
            singularity: job.planner().singularity_margin(),
            clearance_m: job.required_clearance_m(),
        }
    }
}

/// Points at which a candidate task line is checked when a stop is chosen; the continuous
/// certificate of the plan covers the motion between them.
pub const LINE_CHECK_POINTS: usize = 21;

/// Points at which a task line is checked whose σ_min(J) at [`LINE_CHECK_POINTS`] points
/// comes within [`NEAR_MARGIN_FACTOR`] times the singularity margin (as many as a segment's
/// default samples).
pub const DENSE_LINE_CHECK_POINTS: usize = 101;
/// See [`DENSE_LINE_CHECK_POINTS`].
pub const NEAR_MARGIN_FACTOR: f64 = 2.0;

/// How far inside its joint limits a task line is kept at the check points [rad]. The
/// certificate encloses the joints between samples of a task line by a bound on the joint
/// path's length; a line running along a limit cannot be certified however finely it is
/// sampled, one kept this far inside can.
pub const LINE_LIMIT_MARGIN_RAD: f64 = 1e-4;

/// How well a candidate follows its task line: the worst limit excess [rad], the smallest
/// distance of a joint inside its limits (negative beyond) [rad], the smallest
/// singular value of J, the deepest arm penetration [m] and the arm's smallest distance from
/// the world (capped at 1 m) over `n` points of the line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineCheck {
    pub limit_excess_rad: f64,
    pub limit_gap_rad: f64,
    pub sigma_min: f64,
    pub penetration_m: f64,
    pub clearance: Clearance,
}

/// Follow `line` at `n` points (rates zero) and grade it.
pub fn check_task_line(
    model: &RobotModel,
    data: &mut RobotData,
    line: &TaskLine,
    n: usize,
    world: Option<&CollisionWorld>,
) -> Result<LineCheck, TaskLineError> {
    let mut check = LineCheck {
        limit_excess_rad: 0.0,
        limit_gap_rad: f64::INFINITY,
        sigma_min: f64::INFINITY,
        penetration_m: 0.0,
        clearance: Clearance::beyond(1.0),
    };
    let mut q_prev = line.q_start;
    for k in 0..n {
        let sigma = k as f64 / (n - 1) as f64;
        let q = line.joint_state(model, data, sigma, 0.0, 0.0, &q_prev)?.q;
        check.limit_excess_rad = check.limit_excess_rad.max(model.limit_excess(&q));
        for j in 0..N_JOINTS {
            let gap = (q[j] - model.q_lower[j]).min(model.q_upper[j] - q[j]);
            check.limit_gap_rad = check.limit_gap_rad.min(gap);
        }
        check.sigma_min = check.sigma_min.min(min_singular_value(&data.jacobian));
        if let Some(w) = world {
            forward_kinematics(model, data, &line.platform, &q);
            let c = w.arm_clearance(model, data, check.clearance.distance_m);
            check.clearance = check.clearance.min(c);
            check.penetration_m = check.penetration_m.max(-c.distance_m);
        }
        q_prev = q;
    }
    Ok(check)
}

/// Choose the start configuration for `task` with the platform at `platform`: among the IK
/// branches of the start pose whose task line stays within the limits (by
/// [`LINE_LIMIT_MARGIN_RAD`]), above the singularity
/// margin and at least the clearance from the world (at [`LINE_CHECK_POINTS`] points plus
/// the rounding allowance of the certificate), the one closest (max-norm) to `q_near` (the
/// rest pose).
pub fn choose_task_configuration(
    model: &RobotModel,
    data: &mut RobotData,
    platform: &Vector3<f64>,
    task: &Task,
    margins: &TaskMargins,
    world: Option<&CollisionWorld>,
    q_near: &Vector6<f64>,
) -> Result<TaskConfiguration, TaskConfigurationError> {
    let mut found = task_configurations(model, data, platform, task, margins, world, q_near, 1)?;
    Ok(found.swap_remove(0))
}

/// Up to `max` (≥ 1) of the configurations [`choose_task_configuration`] chooses from, the
/// closest to `q_near` first; or why there is none.
#[allow(clippy::too_many_arguments)]
pub fn task_configurations(
    model: &RobotModel,
    data: &mut RobotData,
    platform: &Vector3<f64>,
    task: &Task,
    margins: &TaskMargins,
    world: Option<&CollisionWorld>,
    q_near: &Vector6<f64>,
    max: usize,
) -> Result<Vec<TaskConfiguration>, TaskConfigurationError> {
    let singularity_margin = margins.singularity;
    let required_m = margins.clearance_m + crate::planning::TIGHTNESS_M;
    let start = task.world_from_tool_start();
    let sols = inverse_kinematics_world(model, platform, &start).map_err(|e| match e {
        IkError::Unreachable { residual_m } => TaskConfigurationError::Unreachable { residual_m },
        IkError::NonFinite => TaskConfigurationError::Unreachable {
            residual_m: f64::INFINITY,
        },
    })?;
    // Try the branches nearest to `q_near` first: the first feasible one is the answer.
    let mut order: [(f64, usize); 8] = [(f64::INFINITY, 0); 8];
    for (k, s) in sols.iter().enumerate() {
        let dist = (0..N_JOINTS)
            .map(|i| wrap_pi(s.q[i] - q_near[i]).abs())
            .fold(0.0, f64::max);
        order[k] = (dist, k);
    }
    let order = &mut order[..sols.len()];
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut found: Vec<TaskConfiguration> = Vec::new();
    let (mut best_excess, mut best_sigma) = (f64::INFINITY, 0.0f64);
    let mut best_clearance = Clearance::beyond(f64::NEG_INFINITY);
    for &(_, k) in order.iter() {
        let s = &sols.as_slice()[k];
        let line = TaskLine::new(model, *platform, &start, &task.position_m(), s.q, s.branch);
        let mut checked = check_task_line(model, data, &line, LINE_CHECK_POINTS, world);
        // σ_min(J) is checked at the plan's samples; near the margin it can dip between
        // the check points (the joints move fast there), so such lines are checked densely.
        if checked
            .as_ref()
            .is_ok_and(|c| c.sigma_min < NEAR_MARGIN_FACTOR * singularity_margin)
        {
            checked = check_task_line(model, data, &line, DENSE_LINE_CHECK_POINTS, world);
        }
        let Ok(check) = checked else {
            // The branch is lost along the line: a singularity is crossed.
            best_excess = best_excess.min(0.0);
            continue;
        };
        let excess = LINE_LIMIT_MARGIN_RAD - check.limit_gap_rad;
        best_excess = best_excess.min(excess);
        if excess > 0.0 {
            continue;
        }
        best_sigma = best_sigma.max(check.sigma_min);
        if check.sigma_min < singularity_margin {
            continue;
        }
        if check.clearance.distance_m > best_clearance.distance_m {
            best_clearance = check.clearance;
        }
        if check.clearance.distance_m < required_m {
            continue;
        }
        found.push(TaskConfiguration {
            q_start: s.q,
            branch: s.branch,
            line,
        });
        if found.len() >= max.max(1) {
            break;
        }
    }
    match found.is_empty() {
        false => Ok(found),
        true if best_excess > 0.0 => Err(TaskConfigurationError::JointLimits {
            excess_rad: best_excess,
        }),
        true if best_sigma < singularity_margin => Err(TaskConfigurationError::Singular {
            sigma_min: best_sigma,
        }),
        true => Err(TaskConfigurationError::Collision {
            shortfall_m: required_m - best_clearance.distance_m,
            object: best_clearance.hit.map(|h| h.object),
        }),
    }
}

/// The four arm segments of a task at its stop (4.4.1): arm to the task start, task in,
/// task out, arm back to rest — joint-space cubics (p5 = 0) and the straight task line, all
/// with linear time laws and the durations of (4.29)–(4.31). Stage 2 starts from these.
pub fn task_arm_segments(
    model: &RobotModel,
    task_index: usize,
    task: &Task,
    stop: &Vector3<f64>,
    config: &TaskConfiguration,
    a_max: f64,
) -> [crate::trajectory::Segment; 4] {
    use crate::trajectory::{
        QuarticPath, Segment, SegmentKind, SegmentMotion, TimeLaw, arm_move_duration_s,
        task_line_duration_s,
    };
    let arm_tf = arm_move_duration_s(model, &model.q_rest, &config.q_start, a_max);
    let line_tf = task_line_duration_s(task.approach_distance_m(), a_max);
    let arm = |kind, from: Vector6<f64>, to: Vector6<f64>| Segment {
        task: task_index,
        kind,
        motion: SegmentMotion::Arm {
            platform: *stop,
            path: QuarticPath::new(from, to, Vector6::zeros()),
        },
        time_law: TimeLaw::for_limits(&model.limits, arm_tf, 0.0),
    };
    let line = |kind, outward| Segment {
        task: task_index,
        kind,
        motion: SegmentMotion::Line {
            line: config.line,
            outward,
        },
        time_law: TimeLaw::for_limits(&model.limits, line_tf, 0.0),
    };
    [
        arm(SegmentKind::ArmToTask, model.q_rest, config.q_start),
        line(SegmentKind::TaskIn, false),
        line(SegmentKind::TaskOut, true),
        arm(SegmentKind::ArmToRest, config.q_start, model.q_rest),
    ]
}

/// The arm configuration and the four arm segments of task `task_index` at `stop`, with the
/// job's margins (shared by the benchmark and the optimizer), each stretched where the rule's
/// duration breaks a motion limit; the error names the task.
pub fn arm_segments_at_stop(
    job: &crate::job::Job,
    world: &CollisionWorld,
    data: &mut RobotData,
    task_index: usize,
    stop: &Vector3<f64>,
) -> Result<[crate::trajectory::Segment; 4], crate::planning::PlanError> {
    let model = job.robot().as_ref();
    let config = choose_task_configuration(
        model,
        data,
        stop,
        &job.tasks()[task_index],
        &TaskMargins::of(job),
        Some(world),
        &model.q_rest,
    )
    .map_err(|e| {
        let (check, amount) = e.blocking();
        crate::planning::PlanError::Blocked {
            task: task_index,
            check,
            amount,
            reason: e.to_string(),
        }
    })?;
    arm_segments_for(job, task_index, stop, &config)
}

/// The four arm segments of task `task_index` at `stop` in the configuration `config`, each
/// stretched where the rule's duration breaks a motion limit.
pub fn arm_segments_for(
    job: &crate::job::Job,
    task_index: usize,
    stop: &Vector3<f64>,
    config: &TaskConfiguration,
) -> Result<[crate::trajectory::Segment; 4], crate::planning::PlanError> {
    let model = job.robot().as_ref();
    let task = &job.tasks()[task_index];
    let mut segments = task_arm_segments(
        model,
        task_index,
        task,
        stop,
        config,
        job.planner().a_max_m_s2(),
    );
    // Durations long enough for the robot's motion limits (the arm starts from rest).
    crate::planning::stretch_all(job, &mut segments).map_err(|e| match e {
        crate::planning::PlanError::Segment { kind, reason, .. } => {
            crate::planning::PlanError::Task {
                task: task_index,
                reason: format!("{kind:?}: {reason}"),
            }
        }
        other => other,
    })?;
    Ok(segments)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::{Job, JobLimits};

    fn case1() -> Job {
        let path = format!("{}/examples/thesis-case1.json", env!("CARGO_MANIFEST_DIR"));
        Job::from_json_str(
            &std::fs::read_to_string(path).unwrap(),
            &JobLimits::default(),
        )
        .unwrap()
    }

    #[test]
    fn a_task_line_closer_to_a_joint_limit_than_the_margin_is_refused_and_one_beyond_it_kept() {
        let job = case1();
        let world = job.collision_world();
        let model = job.robot().as_ref().clone();
        let mut data = model.create_data();
        let stop = crate::planning::map_stops(
            &job,
            &crate::planning::ReachMaps::default(),
            &world,
            &mut data,
            0,
            1,
        )
        .unwrap()[0];
        let task = &job.tasks()[0];
        let margins = TaskMargins {
            singularity: 0.01,
            clearance_m: 0.0,
        };
        let choose = |m: &RobotModel, data: &mut RobotData| {
            choose_task_configuration(m, data, &stop, task, &margins, None, &m.q_rest)
        };
        let config = choose(&model, &mut data).unwrap();
        // The largest value of joint 1 along the chosen line, densely.
        let mut q_prev = config.line.q_start;
        let mut q1_max = f64::NEG_INFINITY;
        for k in 0..=2000 {
            let lambda = k as f64 / 2000.0;
            let q = config
                .line
                .joint_state(&model, &mut data, lambda, 0.0, 0.0, &q_prev)
                .unwrap()
                .q;
            q1_max = q1_max.max(q[0]);
            q_prev = q;
        }
        let with_upper = |upper: f64| {
            let mut m = model.clone();
            m.q_upper[0] = upper;
            m
        };
        // Half the margin beyond the line's extreme: that branch is refused.
        let near = with_upper(q1_max + 0.5 * LINE_LIMIT_MARGIN_RAD);
        match choose(&near, &mut data) {
            Ok(c) => assert_ne!(c.branch, config.branch),
            Err(TaskConfigurationError::JointLimits { excess_rad }) => {
                assert!(excess_rad > 0.0 && excess_rad <= 0.5 * LINE_LIMIT_MARGIN_RAD + 1e-6);
            }
            Err(e) => panic!("{e}"),
        }
        // Twice the margin beyond it: the same branch is chosen again.
        let far = with_upper(q1_max + 2.0 * LINE_LIMIT_MARGIN_RAD);
        assert_eq!(choose(&far, &mut data).unwrap().branch, config.branch);
    }
}
