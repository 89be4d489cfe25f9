//! Independent checks of the dynamics: hand-computed gravity torques, the power balance
//! `Σ τ·q̇ = d/dt (T + V)` with energies computed from FK and the link inertias alone,
//! closed-form energy of a platform translation, and the tipping edge forces.

use super::*;
use crate::kinematics::forward_kinematics;
use crate::robot::{N_JOINTS, RobotModel};
use approx::assert_relative_eq;
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use std::f64::consts::FRAC_PI_2;

fn coords(platform: [f64; 3], q: Vector6<f64>) -> Coords {
    let mut c = Coords::zeros();
    c.fixed_rows_mut::<3>(0).copy_from(&Vector3::from(platform));
    c.fixed_rows_mut::<6>(3).copy_from(&q);
    c
}

#[test]
fn static_gravity_torques_match_hand_computed_moment_arms() {
    // Arm stretched horizontally along frame-0 x: q2 = 0 puts link 2 along x1, q3 = π/2
    // continues link 3, the wrist at zero continues the tool.
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let q = coords(
        [0.3, -0.2, 0.7],
        Vector6::new(0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0),
    );
    let tau = *rnea(&model, &mut data, &q, &Coords::zeros(), &Coords::zeros());
    let g = 9.81;
    // Joint 2 (axis +y of frame 0): link 2 (2 kg at 0.125 m), link 3 (2 kg at 0.375 m),
    // tool link (1 kg at 0.6 m): the drive holds −(0.25 + 0.75 + 0.6) g.
    assert_relative_eq!(tau[4], -1.6 * g, epsilon = 1e-9);
    // Joint 3 (same axis, 0.25 m out): link 3 at 0.125 m, tool link at 0.35 m.
    assert_relative_eq!(tau[5], -0.6 * g, epsilon = 1e-9);
    // Joint 5 carries the tool link at 0.1 m from its axis; joints 1, 4, 6 carry nothing.
    assert_relative_eq!(tau[7].abs(), 0.1 * g, epsilon = 1e-9);
    for i in [0, 1, 2, 3, 6, 8] {
        assert!(tau[i].abs() < 1e-9, "tau[{i}] = {}", tau[i]);
    }
    // The floor carries the whole weight.
    assert_relative_eq!(data.ground_force_in_platform.z, 36.0 * g, epsilon = 1e-9);
}

/// A smooth trajectory of all nine coordinates: sums of sinusoids.
fn trajectory(t: f64) -> Coords {
    let mut c = Coords::zeros();
    for i in 0..9 {
        let fi = i as f64;
        c[i] = 0.4 * (0.7 * t + fi).sin() + 0.25 * (1.9 * t + 0.5 * fi).cos() + 0.1 * fi;
    }
    c
}

/// Kinetic plus potential energy from FK, the masses and the inertias only: COM velocities
/// and angular velocities by central differences of the poses.
fn mechanical_energy(model: &RobotModel, t: f64) -> f64 {
    let h = 1e-5;
    let mut d = model.create_data();
    let mut poses = |tt: f64| {
        let c = trajectory(tt);
        let q = Vector6::from_fn(|i, _| c[3 + i]);
        let pl = Vector3::new(c[0], c[1], c[2]);
        forward_kinematics(model, &mut d, &pl, &q);
        let mut bodies = vec![(
            d.world_from_platform * nalgebra::Point3::from(model.platform.com_in_platform),
            d.world_from_platform.rotation,
        )];
        for j in 0..N_JOINTS {
            let f = d.world_from_frame[j + 1];
            bodies.push((
                f * nalgebra::Point3::from(model.bodies[j].com_in_body),
                f.rotation,
            ));
        }
        bodies
    };
    let (plus, now, minus) = (poses(t + h), poses(t), poses(t - h));
    let mut inertias: Vec<(f64, Matrix3<f64>)> =
        vec![(model.platform.mass_kg, model.platform.inertia_com)];
    inertias.extend(model.bodies.iter().map(|b| (b.mass_kg, b.inertia_com)));
    let mut e = 0.0;
    for k in 0..7 {
        let (m, i_body) = inertias[k];
        let v = (plus[k].0 - minus[k].0) / (2.0 * h);
        let dr: Rotation3<f64> = plus[k].1 * minus[k].1.inverse();
        let w = crate::math::rotation_log(&dr) / (2.0 * h);
        let r = now[k].1.matrix();
        let i_world = r * i_body * r.transpose();
        e += 0.5 * m * v.norm_squared() + 0.5 * w.dot(&(i_world * w));
        e += m * model.gravity_m_s2 * now[k].0.z;
    }
    e
}

#[test]
fn power_balance_holds_along_a_smooth_trajectory() {
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let h = 1e-5;
    for step in 0..25 {
        let t = 0.37 * step as f64;
        let q = trajectory(t);
        let qd = (trajectory(t + h) - trajectory(t - h)) / (2.0 * h);
        let qdd = (trajectory(t + h) - 2.0 * q + trajectory(t - h)) / (h * h);
        // Analytic derivatives of the sinusoids are used for precision.
        let mut qd_a = Coords::zeros();
        let mut qdd_a = Coords::zeros();
        for i in 0..9 {
            let fi = i as f64;
            qd_a[i] = 0.4 * 0.7 * (0.7 * t + fi).cos() - 0.25 * 1.9 * (1.9 * t + 0.5 * fi).sin();
            qdd_a[i] =
                -0.4 * 0.49 * (0.7 * t + fi).sin() - 0.25 * 3.61 * (1.9 * t + 0.5 * fi).cos();
        }
        assert!((qd - qd_a).abs().max() < 1e-6 && (qdd - qdd_a).abs().max() < 1e-2);
        let tau = *rnea(&model, &mut data, &q, &qd_a, &qdd_a);
        let power = tau.dot(&qd_a);
        let h2 = 1e-4;
        let de_dt =
            (mechanical_energy(&model, t + h2) - mechanical_energy(&model, t - h2)) / (2.0 * h2);
        assert!(
            (power - de_dt).abs() <= 1e-5 * (1.0 + power.abs()),
            "t = {t}: Σ τ·q̇ = {power}, d/dt(T+V) = {de_dt}"
        );
    }
}

/// Power terms of the rest-to-rest cubic translation by `d` along heading 0.3 rad in `tf`,
/// arm at rest, at time `t` — closed-form motion, no trajectory code involved.
fn cubic_translation_terms(
    model: &RobotModel,
    data: &mut crate::robot::RobotData,
    d: f64,
    tf: f64,
    t: f64,
) -> PowerTerms {
    let s = t / tf;
    let mut q = coords([0.0, 0.0, 0.3], model.q_rest);
    let mut qd = Coords::zeros();
    let mut qdd = Coords::zeros();
    let (x, v, a) = (
        d * (3.0 * s.powi(2) - 2.0 * s.powi(3)),
        d * (6.0 * s - 6.0 * s.powi(2)) / tf,
        d * (6.0 - 12.0 * s) / (tf * tf),
    );
    let (sin, cos) = 0.3f64.sin_cos();
    (q[0], q[1]) = (x * cos, x * sin);
    (qd[0], qd[1]) = (v * cos, v * sin);
    (qdd[0], qdd[1]) = (a * cos, a * sin);
    let tau = *rnea(model, data, &q, &qd, &qdd);
    power_terms(&tau, &qd)
}

/// The accumulator over `n` uniform samples of `terms(t)` on [0, tf].
fn integrate(n: usize, tf: f64, mut terms: impl FnMut(f64) -> PowerTerms) -> Energy {
    let mut acc = EnergyAccumulator::new();
    let dt = tf / (n - 1) as f64;
    for k in 0..n {
        let t = dt * k as f64;
        acc.push(t, &terms(t));
    }
    acc.finish()
}

#[test]
fn a_2_m_rest_to_rest_platform_translation_draws_81_joules() {
    // d = 2 m, a_max = 3 m/s², duration √(6d/a) = 2 s (4.29); arm at rest:
    // E = m v_peak² = 0.375 · m_total · a · d = 81 J (NOTES, derived figures). The power
    // m a·v is a cubic in t, so the integral is exact at any count of four or more samples,
    // even or odd (an even count puts the sign change of the power inside an interval).
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let (d, a_max): (f64, f64) = (2.0, 3.0);
    let tf = (6.0 * d / a_max).sqrt();
    let expected = 0.375 * 36.0 * a_max * d;
    assert_relative_eq!(expected, 81.0, epsilon = 1e-12);
    for n in [4, 5, 11, 100, 101] {
        let e = integrate(n, tf, |t| {
            cubic_translation_terms(&model, &mut data, d, tf, t)
        });
        assert!(
            (e.platform_j - expected).abs() <= 1e-9 * expected,
            "n = {n}: {} J",
            e.platform_j
        );
        assert!(e.arm_j.abs() < 1e-9, "arm at rest draws nothing");
    }
}

proptest::proptest! {
    #[test]
    fn the_cubic_translation_energy_is_the_closed_form_for_any_distance_and_duration(
        d in 0.01f64..10.0,
        tf in 0.2f64..20.0,
        n in 4usize..160,
    ) {
        // v_peak = 1.5 d / tf; without regeneration E = m v_peak² (4.35).
        let model = RobotModel::vincitech();
        let mut data = model.create_data();
        let expected = 36.0 * (1.5 * d / tf).powi(2);
        let e = integrate(n, tf, |t| cubic_translation_terms(&model, &mut data, d, tf, t));
        proptest::prop_assert!(
            (e.platform_j - expected).abs() <= 1e-9 * expected,
            "{} J vs {} J", e.platform_j, expected
        );
    }

    #[test]
    fn the_absolute_integral_of_a_cubic_is_exact_wherever_its_roots_lie(
        r1 in -0.5f64..1.5, r2 in -0.5f64..1.5, r3 in -0.5f64..1.5, scale in -50.0f64..50.0,
    ) {
        // p(t) = scale (t − r1)(t − r2)(t − r3) on [0, 1], four samples (so the cubic through
        // them is p): ∫|p| in closed form from the antiderivative between the sorted roots.
        let p = |t: f64| scale * (t - r1) * (t - r2) * (t - r3);
        let c = [
            -scale * r1 * r2 * r3,
            scale * (r1 * r2 + r1 * r3 + r2 * r3),
            -scale * (r1 + r2 + r3),
            scale,
        ];
        let big_p = |t: f64| c[0] * t + c[1] * t * t / 2.0 + c[2] * t.powi(3) / 3.0 + c[3] * t.powi(4) / 4.0;
        let mut cuts = vec![0.0];
        let mut roots = [r1, r2, r3];
        roots.sort_by(f64::total_cmp);
        cuts.extend(roots.iter().copied().filter(|r| *r > 0.0 && *r < 1.0));
        cuts.push(1.0);
        let expected: f64 = cuts.windows(2).map(|w| (big_p(w[1]) - big_p(w[0])).abs()).sum();
        let e = integrate(4, 1.0, |t| {
            let mut terms = [0.0; 8];
            terms[4] = p(t);
            terms
        });
        proptest::prop_assert!(
            (e.arm_j - expected).abs() <= 1e-9 * (1.0 + scale.abs()),
            "{} vs {}", e.arm_j, expected
        );
        // The rule is exact for a cubic at any count of samples, uniform (the fixed
        // coefficients of uniform spacing) or not (the Lagrange basis of the abscissae).
        for (n, jitter) in [(7, 0.0), (12, 0.0), (7, 0.3), (12, 0.3)] {
            let mut acc = EnergyAccumulator::new();
            for k in 0..n {
                let wobble = if k == 0 || k == n - 1 { 0.0 } else { jitter * ((k * 7) % 5) as f64 / 5.0 };
                let t = (k as f64 + wobble) / (n - 1) as f64;
                let mut terms = [0.0; 8];
                terms[4] = p(t);
                acc.push(t, &terms);
            }
            let e = acc.finish();
            proptest::prop_assert!(
                (e.arm_j - expected).abs() <= 1e-9 * (1.0 + scale.abs()),
                "n = {}, jitter {}: {} vs {}", n, jitter, e.arm_j, expected
            );
        }
    }
}

#[test]
fn at_rest_each_pair_of_opposite_edges_carries_the_total_weight() {
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let weight = 36.0 * 9.81;
    for q in [model.q_rest, Vector6::new(0.4, -0.9, 1.7, 0.5, -0.6, 1.0)] {
        let c = coords([1.0, 2.0, 0.8], q);
        rnea(&model, &mut data, &c, &Coords::zeros(), &Coords::zeros());
        let f = edge_normal_forces(&model, &data);
        assert_relative_eq!(f[0] + f[1], weight, epsilon = 1e-9);
        assert_relative_eq!(f[2] + f[3], weight, epsilon = 1e-9);
        // Independent static split: lever rule with the COM from FK.
        let mut d = model.create_data();
        forward_kinematics(&model, &mut d, &Vector3::zeros(), &q);
        let mut moment_x = 0.0; // Σ m · x_com in the platform frame
        for j in 0..N_JOINTS {
            let p = d.world_from_frame[j + 1] * nalgebra::Point3::from(model.bodies[j].com_in_body);
            moment_x += model.bodies[j].mass_kg * p.x;
        }
        let a = model.platform.half_x_m;
        let f_plus_x = 9.81 * (36.0 * a + moment_x) / (2.0 * a);
        assert_relative_eq!(f[1], f_plus_x, epsilon = 1e-9);
        assert!(tipping_deficit(&f, 10.0) == 0.0);
    }
}

#[test]
fn a_large_platform_acceleration_unloads_the_leading_edge() {
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let q = coords([0.0, 0.0, 0.0], model.q_rest);
    let mut qdd = Coords::zeros();
    qdd[0] = 3.0; // the default a_max: safe
    rnea(&model, &mut data, &q, &Coords::zeros(), &qdd);
    let gentle = edge_normal_forces(&model, &data);
    assert!(gentle.iter().all(|f| *f > 0.0), "{gentle:?}");
    qdd[0] = 25.0; // far beyond Table A.4's 12.7 m/s²
    rnea(&model, &mut data, &q, &Coords::zeros(), &qdd);
    let hard = edge_normal_forces(&model, &data);
    assert!(hard[1] < 0.0, "the +x edge lifts: {hard:?}");
    assert!(hard[0] > gentle[0], "the −x edge takes the load");
    assert!(tipping_deficit(&hard, 10.0) > 10.0);
}

#[test]
fn wheel_friction_adds_k_times_speed_per_wheel() {
    let mut spec = crate::robot::RobotSpec::vincitech();
    spec.wheel_friction_n_s_per_m = 2.0;
    let model = RobotModel::from_spec(spec).unwrap();
    let mut data = model.create_data();
    let q = coords([0.0, 0.0, 0.5], model.q_rest);
    let mut qd = Coords::zeros();
    qd[0] = 1.5;
    let tau = *rnea(&model, &mut data, &q, &qd, &Coords::zeros());
    // Pure translation at constant speed: four wheels × k × v along x, no torque.
    assert_relative_eq!(tau[0], 4.0 * 2.0 * 1.5, epsilon = 1e-12);
    assert!(tau[1].abs() < 1e-12 && tau[2].abs() < 1e-12);
}

#[test]
fn the_absolute_power_integral_handles_sign_changes_exactly_for_linear_power() {
    // p(t) = t − 1 on [0, 2]: ∫|p| = 1, while the plain trapezoid on two samples gives 2.
    let e = integrate(2, 2.0, |t| {
        let mut terms = [0.0; 8];
        terms[2] = t - 1.0;
        terms
    });
    assert_relative_eq!(e.arm_j, 1.0, epsilon = 1e-15);
}

#[test]
fn a_smooth_power_with_sign_changes_converges_at_fourth_order_in_the_sample_spacing() {
    // p(t) = sin 3t − 0.2 on [0, 2] changes sign four times; ∫|p| in closed form between its
    // roots t = (asin 0.2 + 2πk)/3 and (π − asin 0.2 + 2πk)/3.
    let p = |t: f64| (3.0 * t).sin() - 0.2;
    let big_p = |t: f64| -(3.0 * t).cos() / 3.0 - 0.2 * t;
    let a = 0.2f64.asin();
    let mut cuts = vec![0.0];
    for k in 0..2 {
        let base = 2.0 * std::f64::consts::PI * k as f64;
        cuts.extend([(a + base) / 3.0, (std::f64::consts::PI - a + base) / 3.0]);
    }
    cuts.retain(|t| *t <= 2.0);
    cuts.push(2.0);
    let expected: f64 = cuts
        .windows(2)
        .map(|w| (big_p(w[1]) - big_p(w[0])).abs())
        .sum();
    let error = |n: usize| {
        let e = integrate(n, 2.0, |t| {
            let mut terms = [0.0; 8];
            terms[3] = p(t);
            terms
        });
        (e.arm_j - expected).abs() / expected
    };
    let (coarse, fine) = (error(51), error(101));
    assert!(fine < 1e-6, "101 samples: relative error {fine:e}");
    // Halving the spacing divides the error by about 2⁴ (at least 10 allowing for the ends).
    assert!(
        coarse / fine > 10.0,
        "51 → 101 samples: {coarse:e} → {fine:e}"
    );
}

#[test]
fn the_poses_from_the_newton_euler_joint_transforms_are_those_of_forward_kinematics() {
    let model = RobotModel::vincitech();
    let (mut fk, mut ne) = (model.create_data(), model.create_data());
    let platform = Vector3::new(1.2, -0.4, 0.7);
    let q = Vector6::new(0.3, -1.1, 2.0, -0.5, 0.8, 1.9);
    forward_kinematics(&model, &mut fk, &platform, &q);
    rnea(
        &model,
        &mut ne,
        &coords([1.2, -0.4, 0.7], q),
        &Coords::zeros(),
        &Coords::zeros(),
    );
    crate::kinematics::forward_kinematics_from_joints(&model, &mut ne, &platform);
    assert_eq!(fk.world_from_frame, ne.world_from_frame);
    assert_eq!(fk.base_from_frame, ne.base_from_frame);
    assert_eq!(fk.world_from_platform, ne.world_from_platform);
    // The world poses alone, each frame from its parent in the world: the same up to the
    // rounding of the other order of the products.
    let mut world = model.create_data();
    world.parent_from_child = ne.parent_from_child;
    crate::kinematics::world_frames_from_joints(&model, &mut world, &platform);
    assert_eq!(fk.world_from_platform, world.world_from_platform);
    for (a, b) in fk.world_from_frame.iter().zip(&world.world_from_frame) {
        assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-14);
    }
}
