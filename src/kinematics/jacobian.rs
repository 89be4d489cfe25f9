//! Geometric Jacobian (3.10)–(3.14), analytical Jacobian with ZYZ Euler angles (3.15)–(3.19),
//! and the singularity measure.

use crate::math::zyz_from_rotation;
use crate::robot::{N_JOINTS, RobotData, RobotModel};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Fill `data.jacobian`: the geometric Jacobian of frame 6 w.r.t. q in frame-0 axes, linear
/// rows first: column i is `[z_{i−1} × (p_6 − p_{i−1}); z_{i−1}]` (3.12)–(3.14).
/// Requires `forward_kinematics_base` (or `forward_kinematics`) to have run on `data`.
#[inline]
pub fn compute_jacobian(_model: &RobotModel, data: &mut RobotData) {
    let p6 = data.base_from_frame[N_JOINTS].translation.vector;
    for i in 0..N_JOINTS {
        let frame = &data.base_from_frame[i];
        let z = frame.rotation.matrix().column(2).into_owned();
        let lin = z.cross(&(p6 - frame.translation.vector));
        data.jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
        data.jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
}

/// `J̇ q̇` of the geometric Jacobian of [`compute_jacobian`] at the configuration whose frames
/// `data` holds, moving at `qd`: the tool's acceleration `[a; α]` at `q̈ = 0`, so that
/// `[a; α] = J q̈ + J̇ q̇` (the time derivative of (3.10)). With `z_i`, `p_i` the axis and
/// origin of frame i, `ω_i = Σ_{j<i} z_j q̇_j` the angular velocity of frame i and
/// `ṗ_i = Σ_{j<i} z_j × (p_i − p_j) q̇_j` the velocity of its origin, column i of `J̇` is
/// `[ż_i × (p_6 − p_i) + z_i × (ṗ_6 − ṗ_i); ż_i]` with `ż_i = ω_i × z_i`.
pub fn jacobian_derivative_times_rates(data: &RobotData, qd: &Vector6<f64>) -> Vector6<f64> {
    let frames = &data.base_from_frame;
    let axis = |i: usize| frames[i].rotation.matrix().column(2).into_owned();
    let origin = |i: usize| frames[i].translation.vector;
    let z: [Vector3<f64>; N_JOINTS] = std::array::from_fn(axis);
    let p: [Vector3<f64>; N_JOINTS + 1] = std::array::from_fn(origin);
    // Angular velocity and origin velocity of frames 0..=6.
    let mut omega = [Vector3::zeros(); N_JOINTS + 1];
    let mut velocity = [Vector3::zeros(); N_JOINTS + 1];
    for i in 1..=N_JOINTS {
        let turn = z[i - 1] * qd[i - 1];
        omega[i] = omega[i - 1] + turn;
        velocity[i] = velocity[i - 1] + omega[i].cross(&(p[i] - p[i - 1]));
    }
    let (p6, v6) = (p[N_JOINTS], velocity[N_JOINTS]);
    let mut out = Vector6::zeros();
    for i in 0..N_JOINTS {
        let z_dot = omega[i].cross(&z[i]);
        let lin = z_dot.cross(&(p6 - p[i])) + z[i].cross(&(v6 - velocity[i]));
        let col = Vector6::new(lin.x, lin.y, lin.z, z_dot.x, z_dot.y, z_dot.z);
        out += col * qd[i];
    }
    out
}

/// Smallest singular value of a 6×6 Jacobian: the distance to a singular configuration used
/// by the singularity margin (linear rows in m/rad, angular rows in rad/rad).
pub fn min_singular_value(jacobian: &Matrix6<f64>) -> f64 {
    jacobian
        .singular_values_unordered()
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
}

/// The analytical Jacobian is undefined where the ZYZ representation is singular.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum AnalyticJacobianError {
    #[error("ZYZ Euler angles are singular (sin ψ2 = {sin_psi2:.3e}): ψ1 and ψ3 axes align")]
    Singular { sin_psi2: f64 },
}

/// `B(ψ)` mapping ZYZ Euler-angle rates to the angular velocity in frame-0 axes:
/// `ω = ψ̇1 z + ψ̇2 Rz(ψ1) y + ψ̇3 Rz(ψ1) Ry(ψ2) z`.
///
/// The matrix printed in (3.17) is this map expressed in the rotated (tool) frame; since the
/// geometric Jacobian's angular rows are in frame 0 (3.12), the frame-0 form is used here
/// (NOTES 12). Both have determinant ±sin ψ2.
pub fn zyz_rate_matrix(psi: &Vector3<f64>) -> Matrix3<f64> {
    let (s1, c1) = psi[0].sin_cos();
    let (s2, c2) = psi[1].sin_cos();
    Matrix3::new(0.0, -s1, c1 * s2, 0.0, c1, s1 * s2, 1.0, 0.0, c2)
}

/// Analytical Jacobian `J_a = diag(I, B⁻¹(ψ)) J` (3.19), mapping q̇ to `[ṙ; ψ̇]`, where ψ are
/// the ZYZ angles of `base_from_tool_rotation`. Returns the singularity instead of dividing
/// by `sin ψ2` when `|sin ψ2| < 1e-9`.
pub fn analytic_jacobian(
    jacobian: &Matrix6<f64>,
    base_from_tool_rotation: &Matrix3<f64>,
) -> Result<Matrix6<f64>, AnalyticJacobianError> {
    let psi = zyz_from_rotation(base_from_tool_rotation);
    let sin_psi2 = psi[1].sin();
    if sin_psi2.abs() < 1e-9 {
        return Err(AnalyticJacobianError::Singular { sin_psi2 });
    }
    let b_inv = zyz_rate_matrix(&psi)
        .try_inverse()
        .ok_or(AnalyticJacobianError::Singular { sin_psi2 })?;
    let mut ja = *jacobian;
    let ang = b_inv * jacobian.fixed_view::<3, 6>(3, 0);
    ja.fixed_view_mut::<3, 6>(3, 0).copy_from(&ang);
    Ok(ja)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::forward_kinematics_base;
    use crate::math::zyz_from_rotation;
    use nalgebra::{Rotation3, Vector6};
    use proptest::prelude::*;

    fn fk_tool(model: &RobotModel, q: &Vector6<f64>) -> crate::math::Pose {
        let mut d = model.create_data();
        forward_kinematics_base(model, &mut d, q);
        d.base_from_frame[6]
    }

    /// Central finite differences of FK: linear part from positions, angular part from
    /// `log(R(q+h) R(q−h)ᵀ) / 2h`.
    fn numeric_jacobian(model: &RobotModel, q: &Vector6<f64>) -> Matrix6<f64> {
        let h = 1e-6;
        let mut j = Matrix6::zeros();
        for i in 0..N_JOINTS {
            let mut qp = *q;
            let mut qm = *q;
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (fk_tool(model, &qp), fk_tool(model, &qm));
            let lin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let dr: Rotation3<f64> = tp.rotation * tm.rotation.inverse();
            let ang = crate::math::rotation_log(&dr) / (2.0 * h);
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        j
    }

    proptest! {
        #[test]
        fn the_jacobian_derivative_matches_a_central_difference_of_the_jacobian(
            q in proptest::array::uniform6(-3.0f64..3.0),
            qd in proptest::array::uniform6(-2.0f64..2.0)
        ) {
            let model = RobotModel::vincitech();
            let (q, qd) = (Vector6::from(q), Vector6::from(qd));
            let jacobian_at = |q: &Vector6<f64>| {
                let mut d = model.create_data();
                forward_kinematics_base(&model, &mut d, q);
                compute_jacobian(&model, &mut d);
                d.jacobian
            };
            let h = 1e-5;
            let numeric = (jacobian_at(&(q + qd * h)) - jacobian_at(&(q - qd * h))) * qd / (2.0 * h);
            let mut d = model.create_data();
            forward_kinematics_base(&model, &mut d, &q);
            let analytic = jacobian_derivative_times_rates(&d, &qd);
            prop_assert!((analytic - numeric).norm() <= 1e-6 * (1.0 + numeric.norm()),
                "{analytic} vs {numeric}");
        }

        #[test]
        fn the_geometric_jacobian_matches_central_finite_differences(
            q in proptest::array::uniform6(-3.0f64..3.0)
        ) {
            let model = RobotModel::vincitech();
            let mut d = model.create_data();
            let q = Vector6::from(q);
            forward_kinematics_base(&model, &mut d, &q);
            compute_jacobian(&model, &mut d);
            let num = numeric_jacobian(&model, &q);
            prop_assert!((d.jacobian - num).abs().max() <= 1e-6, "{}", d.jacobian - num);
        }

        #[test]
        fn the_analytical_jacobian_predicts_euler_angle_rates(
            q in proptest::array::uniform6(-3.0f64..3.0),
            qd in proptest::array::uniform6(-1.0f64..1.0)
        ) {
            let model = RobotModel::vincitech();
            let mut d = model.create_data();
            let q = Vector6::from(q);
            let qd = Vector6::from(qd);
            forward_kinematics_base(&model, &mut d, &q);
            compute_jacobian(&model, &mut d);
            let r = *d.base_from_frame[6].rotation.matrix();
            let psi = zyz_from_rotation(&r);
            prop_assume!(psi[1].sin().abs() > 0.05);
            let ja = analytic_jacobian(&d.jacobian, &r).unwrap();
            let h = 1e-6;
            let psi_p = zyz_from_rotation(fk_tool(&model, &(q + qd * h)).rotation.matrix());
            let psi_m = zyz_from_rotation(fk_tool(&model, &(q - qd * h)).rotation.matrix());
            let mut rate = (psi_p - psi_m) / (2.0 * h);
            for k in [0, 2] {
                // unwrap ±2π jumps of ψ1, ψ3
                let tau = std::f64::consts::TAU / (2.0 * h);
                rate[k] -= (rate[k] / tau).round() * tau;
            }
            let pred = ja * qd;
            prop_assert!((pred.fixed_rows::<3>(3) - rate).abs().max() < 1e-5,
                "pred {} numeric {}", pred.fixed_rows::<3>(3), rate);
        }
    }

    #[test]
    fn the_analytical_jacobian_reports_the_euler_singularity() {
        let model = RobotModel::vincitech();
        let mut d = model.create_data();
        // Upright: tool z along frame-0 z, sin ψ2 = 0.
        let q = Vector6::new(
            0.0,
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
            0.0,
            0.0,
            0.0,
        );
        forward_kinematics_base(&model, &mut d, &q);
        compute_jacobian(&model, &mut d);
        let r = *d.base_from_frame[6].rotation.matrix();
        assert!(matches!(
            analytic_jacobian(&d.jacobian, &r),
            Err(AnalyticJacobianError::Singular { .. })
        ));
    }

    #[test]
    fn the_upright_pose_is_singular_and_a_bent_pose_is_not() {
        let model = RobotModel::vincitech();
        let mut d = model.create_data();
        let up = Vector6::new(
            0.0,
            -std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
            0.0,
            0.0,
            0.0,
        );
        forward_kinematics_base(&model, &mut d, &up);
        compute_jacobian(&model, &mut d);
        assert!(min_singular_value(&d.jacobian) < 1e-12);
        let bent = Vector6::new(0.3, -1.0, 2.2, 0.4, 0.9, 0.2);
        forward_kinematics_base(&model, &mut d, &bent);
        compute_jacobian(&model, &mut d);
        assert!(min_singular_value(&d.jacobian) > 1e-2);
    }
}
