//! Benchmarks of the robot model: `cargo bench --bench model`.

use criterion::{Criterion, criterion_group, criterion_main};
use mmplan::dynamics::{Coords, EnergyAccumulator, PowerTerms, power_terms, rnea};
use mmplan::kinematics::{compute_jacobian, forward_kinematics_base, inverse_kinematics};
use mmplan::robot::RobotModel;
use nalgebra::Vector6;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let model = RobotModel::vincitech();
    let mut data = model.create_data();
    let q6 = Vector6::new(0.3, -1.0, 2.2, 0.4, 0.9, 0.2);

    c.bench_function("fk_jacobian", |b| {
        b.iter(|| {
            forward_kinematics_base(&model, &mut data, black_box(&q6));
            compute_jacobian(&model, &mut data);
            black_box(data.jacobian[(0, 0)])
        })
    });

    forward_kinematics_base(&model, &mut data, &q6);
    let target = data.base_from_frame[6];
    c.bench_function("ik_all_branches", |b| {
        b.iter(|| inverse_kinematics(&model, black_box(&target)).map(|s| s.len()))
    });

    let q = Coords::from_fn(|i, _| 0.1 * i as f64 + 0.2);
    let qd = Coords::from_fn(|i, _| 0.3 - 0.05 * i as f64);
    let qdd = Coords::from_fn(|i, _| 0.5 * (i as f64).sin());
    c.bench_function("rnea", |b| {
        b.iter(|| {
            rnea(
                &model,
                &mut data,
                black_box(&q),
                black_box(&qd),
                black_box(&qdd),
            )[0]
        })
    });

    // Energy of a 501-sample segment: a joint-space cubic of all nine coordinates.
    let (q0, q1, tf) = (q, q + Coords::repeat(0.5), 2.0);
    let d = q1 - q0;
    let mut power_at = move |s: f64| -> PowerTerms {
        let qs = q0 + d * (3.0 * s * s - 2.0 * s * s * s);
        let qds = d * ((6.0 * s - 6.0 * s * s) / tf);
        let qdds = d * ((6.0 - 12.0 * s) / (tf * tf));
        let tau = *rnea(&model, &mut data, &qs, &qds, &qdds);
        power_terms(&tau, &qds)
    };
    c.bench_function("segment_energy_501", |b| {
        b.iter(|| {
            let mut acc = EnergyAccumulator::new();
            for k in 0..501 {
                let s = k as f64 / 500.0;
                acc.push(s * tf, &power_at(s));
            }
            black_box(acc.finish().total_j())
        })
    });
}

criterion_group!(model_benches, benches);
criterion_main!(model_benches);
