//! The task motion (4.1)–(4.2), (4.21): the tool moves along a straight line with constant
//! orientation while the platform stands still; the joints follow by analytic inverse
//! kinematics with branch tracking, their rates by the inverse Jacobian.

use crate::kinematics::{
    IkBranch, IkError, compute_jacobian, forward_kinematics_base, inverse_kinematics_on_branch,
    jacobian_derivative_times_rates, world_from_base,
};
use crate::math::{Pose, wrap_pi};
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use nalgebra::{Translation3, Vector3, Vector6};

/// Why the joints cannot follow the task line.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TaskLineError {
    #[error(
        "task line point at fraction {fraction:.3} is unreachable ({residual_m:.4} m beyond reach)"
    )]
    Unreachable { fraction: f64, residual_m: f64 },
    #[error("IK branch {branch:?} lost at line fraction {fraction:.3} (a singularity is crossed)")]
    BranchLost { fraction: f64, branch: IkBranch },
    #[error("Jacobian singular at line fraction {fraction:.3} (σ_min = {sigma_min:.2e})")]
    Singular { fraction: f64, sigma_min: f64 },
}

/// Arm joint coordinates [rad], rates [rad/s] and accelerations [rad/s²], len 6 each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointMotion {
    pub q: Vector6<f64>,
    pub qd: Vector6<f64>,
    pub qdd: Vector6<f64>,
}

/// A straight tool line seen from the arm base, with the IK branch to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskLine {
    /// Platform pose `[x, y, θ]` during the task (fixed).
    pub platform: Vector3<f64>,
    /// Tool pose at the line start (d_task before the task), in frame 0.
    pub base_from_start: Pose,
    /// Tool tip at the line end (the task point), in frame 0 [m].
    pub end_in_base: Vector3<f64>,
    /// The IK branch of the start configuration, tracked along the line.
    pub branch: IkBranch,
    /// Joint coordinates at the line start [rad].
    pub q_start: Vector6<f64>,
}

impl TaskLine {
    /// The line from the world tool pose `world_from_start` to the world point `end_world`,
    /// for the platform at `platform`, followed on the IK branch of `q_start`.
    pub fn new(
        model: &RobotModel,
        platform: Vector3<f64>,
        world_from_start: &Pose,
        end_world: &Vector3<f64>,
        q_start: Vector6<f64>,
        branch: IkBranch,
    ) -> Self {
        let base_from_world = world_from_base(model, &platform).inverse();
        TaskLine {
            platform,
            base_from_start: base_from_world * world_from_start,
            end_in_base: base_from_world.transform_point(&(*end_world).into()).coords,
            branch,
            q_start,
        }
    }

    /// Line direction × length in frame 0 [m].
    pub fn displacement_in_base(&self) -> Vector3<f64> {
        self.end_in_base - self.base_from_start.translation.vector
    }

    /// Length of the line [m].
    pub fn length_m(&self) -> f64 {
        self.displacement_in_base().norm()
    }

    /// Joint coordinates, rates and accelerations with the tool at line fraction `sigma`
    /// moving at `sigma_dot`, `sigma_ddot` [1/s, 1/s²]; `q_prev` is the previous sample's q
    /// (for continuity). Fills `data` with the FK and Jacobian of the returned q.
    pub fn joint_state(
        &self,
        model: &RobotModel,
        data: &mut RobotData,
        sigma: f64,
        sigma_dot: f64,
        sigma_ddot: f64,
        q_prev: &Vector6<f64>,
    ) -> Result<JointMotion, TaskLineError> {
        let disp = self.displacement_in_base();
        let pose = Translation3::from(disp * sigma) * self.base_from_start;
        let best =
            inverse_kinematics_on_branch(model, &pose, self.branch).map_err(|e| match e {
                IkError::Unreachable { residual_m } => TaskLineError::Unreachable {
                    fraction: sigma,
                    residual_m,
                },
                IkError::NonFinite => TaskLineError::Unreachable {
                    fraction: sigma,
                    residual_m: f64::INFINITY,
                },
            })?;
        // The solution on the tracked branch; a jump of more than 0.5 rad in one sample
        // means the branch was lost through a singularity.
        let jump = (0..N_JOINTS)
            .map(|i| wrap_pi(best.q[i] - q_prev[i]).abs())
            .fold(0.0, f64::max);
        if jump >= 0.5 {
            return Err(TaskLineError::BranchLost {
                fraction: sigma,
                branch: self.branch,
            });
        }
        // Keep the angles continuous with the previous sample (same 2π representative).
        let q = Vector6::from_fn(|i, _| q_prev[i] + wrap_pi(best.q[i] - q_prev[i]));
        forward_kinematics_base(model, data, &q);
        compute_jacobian(model, data);
        let j = data.jacobian;
        let lu = j.lu();
        let mut twist = nalgebra::Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&(disp * sigma_dot));
        let qd = lu
            .solve(&twist)
            .filter(|v| v.iter().all(|x| x.is_finite()))
            .ok_or(TaskLineError::Singular {
                fraction: sigma,
                sigma_min: 0.0,
            })?;
        // q̈ = J⁻¹ ([a; 0] − J̇ q̇), the tool's orientation fixed along the line.
        let jdot_qd = jacobian_derivative_times_rates(data, &qd);
        let mut acc = nalgebra::Vector6::zeros();
        acc.fixed_rows_mut::<3>(0).copy_from(&(disp * sigma_ddot));
        let qdd = lu.solve(&(acc - jdot_qd)).ok_or(TaskLineError::Singular {
            fraction: sigma,
            sigma_min: 0.0,
        })?;
        Ok(JointMotion { q, qd, qdd })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics;
    use crate::math::rotation_log;
    use approx::assert_relative_eq;

    fn horizontal_tool(point: Vector3<f64>, heading: f64) -> Pose {
        Pose::from_parts(
            Translation3::from(point),
            crate::math::rot_z(heading)
                * nalgebra::Rotation3::from_axis_angle(
                    &Vector3::y_axis(),
                    std::f64::consts::FRAC_PI_2,
                ),
        )
    }

    #[test]
    fn the_tool_stays_on_the_line_with_constant_orientation() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let platform = Vector3::new(0.0, 0.0, 0.0);
        // Task 0.55 m ahead of the arm base along platform x, 0.7 m high.
        let base = world_from_base(&model, &platform).translation.vector;
        let task = Vector3::new(base.x + 0.55, base.y, 0.7);
        let start = horizontal_tool(task - Vector3::x() * 0.1, 0.0);
        let sols = crate::kinematics::inverse_kinematics_world(&model, &platform, &start).unwrap();
        let s0 = sols.iter().find(|s| model.within_limits(&s.q)).unwrap();
        let line = TaskLine::new(&model, platform, &start, &task, s0.q, s0.branch);
        let mut q_prev = s0.q;
        for k in 0..=50 {
            let sigma = k as f64 / 50.0;
            let JointMotion { q, qd, qdd } = line
                .joint_state(&model, &mut data, sigma, 0.3, -0.1, &q_prev)
                .unwrap();
            forward_kinematics(&model, &mut data, &platform, &q);
            let tip = data.world_from_frame[6].translation.vector;
            let on_line = start.translation.vector + (task - start.translation.vector) * sigma;
            assert!(
                (tip - on_line).norm() < 1e-9,
                "off the line by {}",
                (tip - on_line).norm()
            );
            let rot_err =
                rotation_log(&(data.world_from_frame[6].rotation.inverse() * start.rotation))
                    .norm();
            assert!(rot_err < 1e-9);
            // Tool velocity from the Jacobian is along the line, angular velocity zero.
            compute_jacobian(&model, &mut data);
            let twist = data.jacobian * qd;
            assert_relative_eq!(
                twist.fixed_rows::<3>(0).into_owned(),
                line.displacement_in_base() * 0.3,
                epsilon = 1e-9
            );
            assert!(twist.fixed_rows::<3>(3).norm() < 1e-9);
            assert!(qdd.iter().all(|v| v.is_finite()));
            q_prev = q;
        }
    }

    #[test]
    fn joint_accelerations_match_finite_differences_of_the_rates() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let platform = Vector3::new(1.0, 2.0, 0.5);
        let base = world_from_base(&model, &platform);
        let task = base * nalgebra::Point3::new(0.5, 0.1, 0.35);
        let start = horizontal_tool(
            task.coords - crate::math::rot_z(0.5) * Vector3::x() * 0.1,
            0.5,
        );
        let sols = crate::kinematics::inverse_kinematics_world(&model, &platform, &start).unwrap();
        let s0 = sols.iter().next().unwrap();
        let line = TaskLine::new(&model, platform, &start, &task.coords, s0.q, s0.branch);
        // σ(t) = 0.3 + 0.2 t + 0.05 t²
        let state = |t: f64, d: &mut RobotData| {
            line.joint_state(
                &model,
                d,
                0.3 + 0.2 * t + 0.05 * t * t,
                0.2 + 0.1 * t,
                0.1,
                &s0.q,
            )
            .unwrap()
        };
        let h = 1e-5;
        let qdd = state(0.5, &mut data).qdd;
        let qd_p = state(0.5 + h, &mut data).qd;
        let qd_m = state(0.5 - h, &mut data).qd;
        assert_relative_eq!(qdd, (qd_p - qd_m) / (2.0 * h), epsilon = 1e-5);
    }
}
