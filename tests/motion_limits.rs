//! The robot's velocity, acceleration and torque limits hold on every plan of both planners:
//! limits set well below what an unlimited plan of thesis case 2 reaches are kept at every
//! sample (recomputed here from the samples with the Newton–Euler model) and by the mean
//! rates between samples, and the feasibility pass certifies them.

#![allow(clippy::needless_range_loop)] // joint indices address several arrays at once
use mmplan::dynamics::{Coords, rnea};
use mmplan::job::{Job, JobLimits};
use mmplan::planning::{Plan, plan};
use mmplan::robot::{MotionLimitsSpec, RobotModel, RobotSpec};
use serde_json::Value;

fn case2(kind: &str) -> Value {
    let path = format!("{}/examples/thesis-case2.json", env!("CARGO_MANIFEST_DIR"));
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    doc["planner"]["kind"] = kind.into();
    doc["planner"]["max_iterations"] = 25.into();
    doc
}

fn run(doc: &Value) -> Plan {
    let job = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
    plan(&job, crate::shared_maps::control()).unwrap().plan
}

/// Peaks over the samples: platform speed, acceleration, yaw rate, yaw acceleration, and per
/// joint the rate, the torque and the torque needed to hold still.
struct Peaks {
    platform: [f64; 4],
    qd: [f64; 6],
    tau: [f64; 6],
    tau_static: [f64; 6],
}

fn peaks(model: &RobotModel, plan: &Plan) -> Peaks {
    let mut data = model.create_data();
    let mut p = Peaks {
        platform: [0.0; 4],
        qd: [0.0; 6],
        tau: [0.0; 6],
        tau_static: [0.0; 6],
    };
    for s in &plan.samples {
        let mut q = Coords::zeros();
        let mut qd = Coords::zeros();
        let mut qdd = Coords::zeros();
        for i in 0..3 {
            q[i] = s.platform[i];
            qd[i] = s.platform_velocity[i];
            qdd[i] = s.platform_acceleration[i];
        }
        for i in 0..6 {
            q[3 + i] = s.q[i];
            qd[3 + i] = s.qd[i];
            qdd[3 + i] = s.qdd[i];
        }
        let tau = *rnea(model, &mut data, &q, &qd, &qdd);
        let hold = *rnea(model, &mut data, &q, &Coords::zeros(), &Coords::zeros());
        let v = s.platform_velocity;
        let a = s.platform_acceleration;
        for (slot, x) in
            p.platform
                .iter_mut()
                .zip([v.x.hypot(v.y), a.x.hypot(a.y), v.z.abs(), a.z.abs()])
        {
            *slot = slot.max(x);
        }
        for i in 0..6 {
            p.qd[i] = p.qd[i].max(s.qd[i].abs());
            p.tau[i] = p.tau[i].max(tau[3 + i].abs());
            p.tau_static[i] = p.tau_static[i].max(hold[3 + i].abs());
        }
    }
    p
}

/// The largest mean rate between consecutive samples: platform speed and per joint, each with
/// the segment it occurs in.
fn mean_rates(plan: &Plan) -> ((f64, usize), [(f64, usize); 6]) {
    let mut speed = (0.0f64, 0);
    let mut joints = [(0.0f64, 0); 6];
    for w in plan.samples.windows(2) {
        let dt = w[1].t_s - w[0].t_s;
        if dt <= 0.0 {
            continue;
        }
        let v = (w[1].platform.xy() - w[0].platform.xy()).norm() / dt;
        if v > speed.0 {
            speed = (v, w[1].segment);
        }
        for i in 0..6 {
            let r = (w[1].q[i] - w[0].q[i]).abs() / dt;
            if r > joints[i].0 {
                joints[i] = (r, w[1].segment);
            }
        }
    }
    (speed, joints)
}

#[test]
fn limits_below_the_unlimited_peaks_are_kept_by_both_planners() {
    let model = RobotModel::vincitech();
    let free = run(&case2("benchmark"));
    assert!(free.feasible, "{}", free.feasibility.describe());
    let p = peaks(&model, &free);
    // Two thirds of every peak; a torque limit well above the holding torque (other stops
    // hold the arm in other configurations).
    let third = |x: f64| 2.0 * x / 3.0;
    let limits = MotionLimitsSpec {
        platform_speed_m_s: Some(third(p.platform[0])),
        platform_acceleration_m_s2: Some(third(p.platform[1])),
        platform_yaw_rate_rad_s: Some(third(p.platform[2]).max(0.05)),
        platform_yaw_acceleration_rad_s2: Some(third(p.platform[3]).max(0.05)),
        joint_velocity_rad_s: Some(p.qd.iter().map(|&x| third(x).max(0.3)).collect()),
        joint_torque_n_m: Some(
            (0..6)
                .map(|i| third(p.tau[i]).max(2.0 * p.tau_static[i]).max(1.5))
                .collect(),
        ),
        ..Default::default()
    };
    let robot = RobotSpec {
        limits: limits.clone(),
        ..RobotSpec::vincitech()
    };
    let limited_model = RobotModel::from_spec(robot.clone()).unwrap();
    let modes: [(&str, Value); 5] = [
        ("benchmark", serde_json::json!({})),
        ("optimized", serde_json::json!({})),
        ("benchmark", serde_json::json!({"objective": "time"})),
        ("optimized", serde_json::json!({"objective": "time"})),
        ("optimized", serde_json::json!({"cycle_time_s": "limited"})),
    ];
    let mut limited_duration_s = f64::NAN;
    for (kind, mut options) in modes {
        // The takt: the limited plan's own duration at the thesis' rule.
        if options["cycle_time_s"] == "limited" {
            options["cycle_time_s"] = limited_duration_s.into();
        }
        let mut doc = case2(kind);
        doc["robot"] = serde_json::to_value(&robot).unwrap();
        for (k, v) in options.as_object().unwrap() {
            doc["planner"][k] = v.clone();
        }
        let kind = format!("{kind} {options}");
        let kind = kind.as_str();
        let plan = run(&doc);
        assert!(plan.feasible, "{kind}: {}", plan.feasibility.describe());
        if kind == "optimized {}" {
            limited_duration_s = plan.duration_s;
        }
        if let Some(takt) = options["cycle_time_s"].as_f64() {
            assert!(plan.duration_s <= takt * (1.0 + 1e-9), "{kind}");
        }
        let q = peaks(&limited_model, &plan);
        let lim = &limited_model.limits;
        let platform_limits = [
            lim.platform_speed_m_s,
            lim.platform_acceleration_m_s2,
            lim.platform_yaw_rate_rad_s,
            lim.platform_yaw_acceleration_rad_s2,
        ];
        for (k, (seen, limit)) in q.platform.iter().zip(platform_limits).enumerate() {
            assert!(
                *seen <= limit * (1.0 + 1e-9),
                "{kind}: platform {k}: {seen} > {limit}"
            );
        }
        for i in 0..6 {
            assert!(
                q.qd[i] <= lim.joint_velocity_rad_s[i] * (1.0 + 1e-9),
                "{kind}: q̇{i}"
            );
            assert!(
                q.tau[i] <= lim.joint_torque_n_m[i] * (1.0 + 1e-9),
                "{kind}: τ{i}"
            );
        }
        let (speed, joints) = mean_rates(&plan);
        let describe = |k: usize| format!("{:?}", plan.segments[k].kind);
        assert!(
            speed.0 <= lim.platform_speed_m_s,
            "{kind}: mean speed {speed:?} in {}",
            describe(speed.1)
        );
        for i in 0..6 {
            assert!(
                joints[i].0 <= lim.joint_velocity_rad_s[i],
                "{kind}: mean q̇{i} {:?} > {} in {}",
                joints[i],
                lim.joint_velocity_rad_s[i],
                describe(joints[i].1)
            );
        }
        // The limits cost time: at the thesis' durations the limited plan is slower than the
        // unlimited benchmark.
        if options.as_object().unwrap().is_empty() {
            assert!(plan.duration_s > free.duration_s, "{kind}");
        }
    }
}

#[test]
fn a_torque_limit_below_the_holding_torque_fails_naming_the_joint() {
    let mut doc = case2("benchmark");
    let robot = RobotSpec {
        limits: MotionLimitsSpec {
            joint_torque_n_m: Some(vec![100.0, 0.5, 100.0, 100.0, 100.0, 100.0]),
            ..Default::default()
        },
        ..RobotSpec::vincitech()
    };
    doc["robot"] = serde_json::to_value(&robot).unwrap();
    let job = Job::from_json_str(&doc.to_string(), &JobLimits::default()).unwrap();
    let err = plan(&job, crate::shared_maps::control())
        .unwrap_err()
        .to_string();
    assert!(err.contains("joint 2"), "{err}");
    assert!(err.contains("hold"), "{err}");
}
