//! Closed-form inverse kinematics of the arm (3.20)–(3.30): all real solutions for a tool
//! pose in frame 0.
//!
//! Derivation (in q directly; the DH rotation uses q, NOTES 1–2). The wrist centre
//! `p_w = p_6 − L_m,4 · z_6` (3.21) depends on q1..q3 only:
//! `p_w = (r cos q1, r sin q1, L_m,1 + h)` with `r = L_m,2 cos q2 + L_m,3 sin(q2+q3)` and
//! `h = −L_m,2 sin q2 + L_m,3 cos(q2+q3)`. Hence
//! * q1 = atan2(K1·y_w, K1·x_w) (3.22), so that r = K1·ρ with ρ = √(x_w² + y_w²);
//! * the planar two-link problem in (r, h): with δ = π/2 − q3,
//!   cos δ = (r² + h² − L2² − L3²)/(2 L2 L3) (the cosine rule (3.23)–(3.24)),
//!   δ = −K2·acos(…), so that θ3 = q3 − π/2 has the sign K2;
//!   q2 = −(atan2(h, r) − atan2(L3 sin δ, L2 + L3 cos δ)) (3.25);
//! * `R_6^3 = (R_3^0)ᵀ R_6^0 = Rz(q4) Ry(q5) Rz(q6)` (3.26) — a ZYZ rotation — so
//!   q5 = K3·atan2(√(φ13² + φ23²), φ33) (3.27), and for sin q5 ≠ 0
//!   q4 = atan2(K3 φ23, K3 φ13) (3.28), q6 = atan2(K3 φ32, −K3 φ31) (3.29).
//!
//! The printed sign rules (3.27)–(3.29) are replaced by this derivation; every solution is
//! verified by FK in the tests. Branch labels: K1 = +1 when the wrist centre lies on the +x1
//! side of joint 1 (no base flip), K2 = sign θ3 (elbow), K3 = sign θ5 (wrist flip).

use super::fk::world_from_base;
use crate::math::{Pose, wrap_pi};
use crate::robot::{N_JOINTS, RobotModel};
use nalgebra::{Vector3, Vector6};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Branch label `[K1, K2, K3]`, each ±1 (3.30).
pub type IkBranch = [i8; 3];

/// One inverse-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IkSolution {
    /// Joint coordinates [rad], len 6; each angle is the 2π-representative that lies within
    /// (or, failing that, closest to) the joint's limits.
    pub q: Vector6<f64>,
    pub branch: IkBranch,
}

/// All distinct real solutions (at most 8), stored without allocation.
#[derive(Debug, Clone, Copy)]
pub struct IkSolutions {
    solutions: [IkSolution; 8],
    len: usize,
    /// The wrist centre is on the joint-1 axis: q1 is arbitrary (q1 = 0 or π is returned).
    pub shoulder_singular: bool,
    /// sin q5 = 0: only q4 ± q6 is defined (q4 = 0 is returned).
    pub wrist_singular: bool,
}

impl IkSolutions {
    pub fn as_slice(&self) -> &[IkSolution] {
        &self.solutions[..self.len]
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn iter(&self) -> std::slice::Iter<'_, IkSolution> {
        self.as_slice().iter()
    }
    fn push_distinct(&mut self, s: IkSolution) {
        let same = |a: &IkSolution| (0..N_JOINTS).all(|i| wrap_pi(a.q[i] - s.q[i]).abs() < 1e-9);
        if !self.as_slice().iter().any(same) {
            self.solutions[self.len] = s;
            self.len += 1;
        }
    }
}

/// Why a pose has no inverse-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The wrist centre is outside the arm's reach annulus by `residual_m`.
    #[error("pose unreachable: the wrist centre is {residual_m:.4} m outside the arm's reach")]
    Unreachable { residual_m: f64 },
    #[error("pose contains non-finite numbers")]
    NonFinite,
}

/// Choose the 2π-representative of `angle` inside `[lo, hi]`, or else the one closest to it.
fn into_limits(angle: f64, lo: f64, hi: f64) -> f64 {
    let base = wrap_pi(angle);
    let mid = 0.5 * (lo + hi);
    let mut best = base;
    let mut best_key = (f64::INFINITY, f64::INFINITY);
    for k in -2..=2 {
        let c = base + TAU * f64::from(k);
        let outside = (lo - c).max(c - hi).max(0.0);
        let key = (outside, (c - mid).abs());
        if key < best_key {
            best_key = key;
            best = c;
        }
    }
    best
}

/// q6 such that `Rz(q4) Ry(q5) Rz(q6)` best matches `r36`.
fn residual_q6(r36: &nalgebra::Matrix3<f64>, q4: f64, q5: f64) -> f64 {
    let rest = (crate::math::rot_z(q4)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), q5))
    .matrix()
    .transpose()
        * r36;
    rest[(1, 0)].atan2(rest[(0, 0)])
}

/// All solutions for the tool pose `base_from_tool` (frame 6 in frame 0) (3.20)–(3.30).
pub fn inverse_kinematics(
    model: &RobotModel,
    base_from_tool: &Pose,
) -> Result<IkSolutions, IkError> {
    let wrist = WristCentre::of(model, base_from_tool)?;
    let mut out = IkSolutions {
        solutions: [IkSolution {
            q: Vector6::zeros(),
            branch: [0; 3],
        }; 8],
        len: 0,
        shoulder_singular: wrist.shoulder_singular,
        wrist_singular: false,
    };
    for k1 in [-1i8, 1] {
        for k2 in [-1i8, 1] {
            let arm = wrist.arm(model, k1, k2);
            for k3 in [-1i8, 1] {
                let (solution, wrist_singular) = arm.solution(model, k3);
                out.wrist_singular |= wrist_singular;
                out.push_distinct(solution);
            }
        }
    }
    Ok(out)
}

/// The solution on one branch `[K1, K2, K3]` (3.30) for the tool pose `base_from_tool`: the
/// member of [`inverse_kinematics`]' solutions with that label, computed alone (at a
/// singularity, where [`inverse_kinematics`] keeps only one of coinciding solutions, it is
/// returned under every label that yields it).
pub fn inverse_kinematics_on_branch(
    model: &RobotModel,
    base_from_tool: &Pose,
    branch: IkBranch,
) -> Result<IkSolution, IkError> {
    let wrist = WristCentre::of(model, base_from_tool)?;
    let [k1, k2, k3] = branch;
    Ok(wrist.arm(model, k1, k2).solution(model, k3).0)
}

/// The tool orientation and the wrist centre (3.21) of a reachable pose.
struct WristCentre {
    rot: nalgebra::Matrix3<f64>,
    pw: Vector3<f64>,
    hz: f64,
    acos_delta: f64,
    shoulder_singular: bool,
}

/// Joints 1–3 of one shoulder and elbow branch and the wrist rotation `R_6^3` they leave.
struct ArmSolution {
    q123: [f64; 3],
    k12: [i8; 2],
    r36: nalgebra::Matrix3<f64>,
}

impl WristCentre {
    /// The wrist centre of `base_from_tool` (3.21), if it lies within the arm's reach.
    fn of(model: &RobotModel, base_from_tool: &Pose) -> Result<Self, IkError> {
        let rot = base_from_tool.rotation.matrix();
        let p = base_from_tool.translation.vector;
        if rot.iter().chain(p.iter()).any(|v| !v.is_finite()) {
            return Err(IkError::NonFinite);
        }
        let (d1, a2, d4, d6) = (
            model.dh[0].d_m,
            model.dh[1].a_m,
            model.dh[3].d_m,
            model.dh[5].d_m,
        );
        let z6 = rot.column(2);
        let pw = p - z6 * d6; // (3.21)
        let rho = pw.x.hypot(pw.y);
        let hz = pw.z - d1;
        let dist = rho.hypot(hz);
        let (reach_lo, reach_hi) = ((a2 - d4).abs(), a2 + d4);
        const TOL: f64 = 1e-12;
        if dist > reach_hi + TOL {
            return Err(IkError::Unreachable {
                residual_m: dist - reach_hi,
            });
        }
        if dist < reach_lo - TOL {
            return Err(IkError::Unreachable {
                residual_m: reach_lo - dist,
            });
        }
        let cos_delta = ((dist * dist - a2 * a2 - d4 * d4) / (2.0 * a2 * d4)).clamp(-1.0, 1.0);
        Ok(WristCentre {
            rot: *rot,
            pw,
            hz,
            acos_delta: cos_delta.acos(),
            shoulder_singular: rho < 1e-12,
        })
    }

    /// Joints 1–3 for shoulder branch `k1` (3.22) and elbow branch `k2` (3.23)–(3.25), and
    /// `R_6^3` (3.26).
    fn arm(&self, model: &RobotModel, k1: i8, k2: i8) -> ArmSolution {
        let (a2, d4) = (model.dh[1].a_m, model.dh[3].d_m);
        let pw = &self.pw;
        let q1 = if self.shoulder_singular {
            if k1 > 0 { 0.0 } else { PI }
        } else {
            (f64::from(k1) * pw.y).atan2(f64::from(k1) * pw.x) // (3.22)
        };
        let r = pw.x * q1.cos() + pw.y * q1.sin();
        let delta = -f64::from(k2) * self.acos_delta;
        let q3 = FRAC_PI_2 - delta; // (3.24)
        let q2 = -(self.hz.atan2(r) - (d4 * delta.sin()).atan2(a2 + d4 * delta.cos())); // (3.25)
        let base_from_3 = model.dh[0].parent_from_child(q1)
            * model.dh[1].parent_from_child(q2)
            * model.dh[2].parent_from_child(q3);
        ArmSolution {
            q123: [q1, q2, q3],
            k12: [k1, k2],
            r36: base_from_3.rotation.matrix().transpose() * self.rot, // (3.26)
        }
    }
}

impl ArmSolution {
    /// The full solution for wrist branch `k3` (3.27)–(3.29), and whether the wrist is
    /// singular (sin q5 = 0).
    fn solution(&self, model: &RobotModel, k3: i8) -> (IkSolution, bool) {
        let r36 = &self.r36;
        let s5 = r36[(0, 2)].hypot(r36[(1, 2)]);
        let singular = s5 < 1e-10;
        let (q4, q5, q6);
        if singular {
            q4 = 0.0;
            q5 = if r36[(2, 2)] > 0.0 { 0.0 } else { PI };
            q6 = residual_q6(r36, q4, q5);
        } else {
            let k = f64::from(k3);
            q5 = k * s5.atan2(r36[(2, 2)]); // (3.27)
            q4 = (k * r36[(1, 2)]).atan2(k * r36[(0, 2)]); // (3.28)
            // (3.29) would read q6 = atan2(k φ32, −k φ31); taking it from the rest
            // rotation Rz(q6) = (Rz(q4) Ry(q5))ᵀ R_6^3 keeps the pose exact even when
            // q4 is ill-conditioned near sin q5 = 0.
            q6 = residual_q6(r36, q4, q5);
        }
        let [q1, q2, q3] = self.q123;
        let raw = [q1, q2, q3, q4, q5, q6];
        let q = Vector6::from_fn(|i, _| into_limits(raw[i], model.q_lower[i], model.q_upper[i]));
        let [k1, k2] = self.k12;
        (
            IkSolution {
                q,
                branch: [k1, k2, k3],
            },
            singular,
        )
    }
}

/// Inverse kinematics for a tool pose in the world with the platform at `[x, y, θ]`:
/// the target in frame 0 is `(world_from_base)⁻¹ · world_from_tool` (NOTES 5).
pub fn inverse_kinematics_world(
    model: &RobotModel,
    platform: &Vector3<f64>,
    world_from_tool: &Pose,
) -> Result<IkSolutions, IkError> {
    if platform.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFinite);
    }
    let base_from_tool = world_from_base(model, platform).inverse() * world_from_tool;
    inverse_kinematics(model, &base_from_tool)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{compute_jacobian, forward_kinematics_base, min_singular_value};
    use crate::robot::RobotData;
    use proptest::prelude::*;

    fn fk(model: &RobotModel, data: &mut RobotData, q: &Vector6<f64>) -> Pose {
        forward_kinematics_base(model, data, q);
        data.base_from_frame[6]
    }

    fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
        let dp = (a.translation.vector - b.translation.vector).norm();
        let dr = crate::math::rotation_log(&(a.rotation.inverse() * b.rotation)).norm();
        (dp, dr)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        #[test]
        fn every_solution_reproduces_the_pose_and_the_generating_q_is_found(
            q in proptest::array::uniform6(-3.1f64..3.1)
        ) {
            let model = RobotModel::vincitech();
            let mut data = model.create_data();
            let q = Vector6::from(q);
            let target = fk(&model, &mut data, &q);
            compute_jacobian(&model, &mut data);
            let sols = inverse_kinematics(&model, &target).unwrap();
            prop_assert!(!sols.is_empty());
            for s in sols.iter() {
                let (dp, dr) = pose_error(&fk(&model, &mut data, &s.q), &target);
                prop_assert!(dp <= 1e-9 && dr <= 1e-9, "branch {:?}: {dp:e} m {dr:e} rad", s.branch);
            }
            // No branch is missed: away from singularities the generating q is among them,
            // and all eight branches are distinct FK-consistent solutions.
            prop_assume!(!sols.shoulder_singular && !sols.wrist_singular);
            prop_assume!(q[4].sin().abs() > 1e-6 && (q[2] - FRAC_PI_2).sin().abs() > 1e-6);
            let found = sols.iter().any(|s| (0..6).all(|i| wrap_pi(s.q[i] - q[i]).abs() < 1e-7));
            prop_assert!(found, "q {q} not among {:?}", sols.as_slice());
            prop_assert_eq!(sols.len(), 8);
            let mut branches: Vec<IkBranch> = sols.iter().map(|s| s.branch).collect();
            branches.sort();
            branches.dedup();
            prop_assert_eq!(branches.len(), 8);
        }

        #[test]
        fn the_solution_on_a_branch_is_the_member_of_all_solutions_with_its_label(
            q in proptest::array::uniform6(-3.1f64..3.1)
        ) {
            let model = RobotModel::vincitech();
            let mut data = model.create_data();
            let pose = fk(&model, &mut data, &Vector6::from(q));
            let all = inverse_kinematics(&model, &pose).unwrap();
            for s in all.iter() {
                let alone = inverse_kinematics_on_branch(&model, &pose, s.branch).unwrap();
                prop_assert_eq!(alone, *s);
            }
        }

        #[test]
        fn branch_labels_follow_their_definitions(q in proptest::array::uniform6(-3.1f64..3.1)) {
            let model = RobotModel::vincitech();
            let mut data = model.create_data();
            let target = fk(&model, &mut data, &Vector6::from(q));
            let sols = inverse_kinematics(&model, &target).unwrap();
            prop_assume!(!sols.wrist_singular && !sols.shoulder_singular);
            for s in sols.iter() {
                forward_kinematics_base(&model, &mut data, &s.q);
                let wrist_in_1 = data.base_from_frame[1]
                    .inverse_transform_point(&data.base_from_frame[4].translation.vector.into());
                prop_assert_eq!(wrist_in_1.x > 0.0, s.branch[0] > 0);
                let theta3 = s.q[2] - FRAC_PI_2;
                prop_assume!(theta3.sin().abs() > 1e-9);
                prop_assert_eq!(theta3.sin() > 0.0, s.branch[1] > 0);
                prop_assert_eq!(s.q[4].sin() > 0.0, s.branch[2] > 0);
            }
        }
    }

    #[test]
    fn an_unreachable_pose_reports_its_residual_distance() {
        let model = RobotModel::vincitech();
        // Tool pointing along +x with its tip 1 m out: wrist at (0.8, 0, 0.6) → 0.8 m from
        // the shoulder at (0, 0, 0.1) in the horizontal and 0.5 up: distance √(0.64+0.25).
        let target = Pose::from_parts(
            nalgebra::Translation3::new(1.0, 0.0, 0.6),
            nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
        );
        match inverse_kinematics(&model, &target) {
            Err(IkError::Unreachable { residual_m }) => {
                let expected = (0.64f64 + 0.25).sqrt() - 0.5;
                assert!((residual_m - expected).abs() < 1e-12, "{residual_m}");
            }
            other => panic!("expected unreachable, got {other:?}"),
        }
    }

    #[test]
    fn a_non_finite_pose_is_an_error_not_nan() {
        let model = RobotModel::vincitech();
        let mut target = Pose::identity();
        target.translation.vector.x = f64::NAN;
        assert_eq!(
            inverse_kinematics(&model, &target).unwrap_err(),
            IkError::NonFinite
        );
    }

    #[test]
    fn the_wrist_singular_upright_pose_returns_verified_solutions() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let q = Vector6::new(0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0);
        let target = fk(&model, &mut data, &q);
        compute_jacobian(&model, &mut data);
        assert!(min_singular_value(&data.jacobian) < 1e-9);
        let sols = inverse_kinematics(&model, &target).unwrap();
        assert!(sols.shoulder_singular && sols.wrist_singular);
        for s in sols.iter() {
            let (dp, dr) = pose_error(&fk(&model, &mut data, &s.q), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }

    #[test]
    fn world_ik_accounts_for_the_platform_pose() {
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let platform = Vector3::new(-1.0, 3.0, 0.4);
        let q = Vector6::new(0.5, -1.2, 2.0, 0.3, 0.8, -0.4);
        crate::kinematics::forward_kinematics(&model, &mut data, &platform, &q);
        let tool = data.world_from_frame[6];
        let sols = inverse_kinematics_world(&model, &platform, &tool).unwrap();
        assert!(sols.iter().any(|s| (s.q - q).abs().max() < 1e-9));
    }

    #[test]
    fn angles_are_mapped_into_the_joint_limits_when_possible() {
        // Joint 3's range [55°, 250°] needs the representative above π.
        let lo = 55f64.to_radians();
        let hi = 250f64.to_radians();
        let a = into_limits(-2.0, lo, hi);
        assert!((a - (-2.0 + TAU)).abs() < 1e-12);
        assert!(into_limits(10.0, -PI, PI).abs() <= PI);
    }
}
