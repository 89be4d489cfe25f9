use super::convergence::relative_costs;
use super::*;
use crate::job::Job;
use crate::math::world_from_platform;
use crate::optimize::HistoryEntry;
use crate::planning::optimized::{ConvergenceHistory, SegmentHistory};
use crate::planning::{Plan, plan_benchmark};
use crate::trajectory::{Sample, SegmentKind};
use approx::assert_relative_eq;
use nalgebra::{Point3, Vector3};
use std::sync::OnceLock;

fn case1() -> &'static (Job, Plan) {
    static CASE: OnceLock<(Job, Plan)> = OnceLock::new();
    CASE.get_or_init(|| {
        let text = include_str!("../../examples/thesis-case1.json");
        let job = Job::from_json_str(text, &crate::job::JobLimits::default()).unwrap();
        let plan = plan_benchmark(&job).unwrap();
        (job, plan)
    })
}

fn sample(t_s: f64, power_arm_w: f64, power_platform_w: f64) -> Sample {
    let mut s = case1().1.samples[0];
    s.t_s = t_s;
    s.power_arm_w = power_arm_w;
    s.power_platform_w = power_platform_w;
    s
}

fn well_formed(svg: &str) -> roxmltree::Document<'_> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    assert!(!svg.contains("NaN"), "NaN in the SVG");
    for node in doc.descendants() {
        for a in node.attributes() {
            assert!(
                !a.value().contains("inf"),
                "non-finite {}={}",
                a.name(),
                a.value()
            );
        }
    }
    doc
}

fn entry(iteration: u64, best_cost: f64, penalized: bool) -> HistoryEntry {
    HistoryEntry {
        iteration,
        best_cost,
        best_penalty: if penalized { 1e3 } else { 0.0 },
        penalized,
        evaluations: iteration * 10,
        unchanged_iterations: 0,
        elapsed_s: 0.0,
    }
}

#[test]
fn a_platform_point_is_placed_like_the_full_world_from_platform_transform() {
    let pose = Vector3::new(1.5, -0.4, 2.2);
    let r = Vector3::new(0.35, -0.2, 0.3);
    let expected = world_from_platform(&pose) * Point3::from(r);
    let (x, y) = scene::world_xy_m(&pose, &r);
    assert_relative_eq!(x, expected.x, epsilon = 1e-14);
    assert_relative_eq!(y, expected.y, epsilon = 1e-14);
}

#[test]
fn a_yawed_obstacle_and_the_task_arrows_are_placed_in_the_world() {
    let mut doc: serde_json::Value =
        serde_json::from_str(include_str!("../../examples/thesis-case1.json")).unwrap();
    doc["obstacles"] = serde_json::json!([
        {"center_m": [1.0, 2.0], "size_m": [0.4, 0.2, 0.3], "yaw_rad": std::f64::consts::FRAC_PI_2}
    ]);
    let job = Job::from_json_str(&doc.to_string(), &crate::job::JobLimits::default()).unwrap();
    let scene = scene::Scene::new(&job, &case1().1);
    // Yawed by 90°: the 0.4 m side lies along world y.
    let c = scene.obstacles[0];
    let xs = c.map(|p| p.0);
    let ys = c.map(|p| p.1);
    let span = |v: [f64; 4]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert_relative_eq!(span(xs), 0.2, epsilon = 1e-12);
    assert_relative_eq!(span(ys), 0.4, epsilon = 1e-12);
    assert_relative_eq!(xs.iter().sum::<f64>() / 4.0, 1.0, epsilon = 1e-12);
    // Each arrow ends at its task and points along the approach direction.
    for (mark, task) in scene.tasks.iter().zip(job.tasks()) {
        let p = task.position_m();
        assert_eq!(mark.point, (p.x, p.y));
        assert_eq!(mark.head[0], mark.point);
        let d = task.approach_direction();
        let length = task.approach_distance_m().max(scene::MIN_ARROW_M);
        assert_relative_eq!(mark.tail.0, p.x - length * d.x, epsilon = 1e-12);
        assert_relative_eq!(mark.tail.1, p.y - length * d.y, epsilon = 1e-12);
    }
    // The start footprint has the platform's side lengths.
    let start = scene.start.unwrap();
    let side = |a: scene::Xy, b: scene::Xy| (a.0 - b.0).hypot(a.1 - b.1);
    let platform = &job.robot().platform;
    assert_relative_eq!(
        side(start.corners[0], start.corners[1]),
        2.0 * platform.half_x_m,
        epsilon = 1e-12
    );
    assert_relative_eq!(
        side(start.corners[1], start.corners[2]),
        2.0 * platform.half_y_m,
        epsilon = 1e-12
    );
}

#[test]
fn constant_power_cumulates_to_power_times_time() {
    let samples: Vec<Sample> = (0..=10).map(|i| sample(0.1 * i as f64, 5.0, 2.0)).collect();
    let curve = cumulative_energy(&samples);
    assert_eq!(curve.t_s.len(), 11);
    assert_relative_eq!(curve.arm_j[10], 5.0, epsilon = 1e-12);
    assert_relative_eq!(curve.platform_j[10], 2.0, epsilon = 1e-12);
    assert_relative_eq!(curve.total_j(5), 3.5, epsilon = 1e-12);
}

#[test]
fn a_linear_power_ramp_is_integrated_exactly() {
    // P(t) = 4 t on [0, 2]: the energy is 2 t², exact under the trapezoid rule.
    let samples: Vec<Sample> = (0..=8)
        .map(|i| 0.25 * i as f64)
        .map(|t| sample(t, 4.0 * t, 0.0))
        .collect();
    let curve = cumulative_energy(&samples);
    for (t, e) in curve.t_s.iter().zip(&curve.arm_j) {
        assert_relative_eq!(*e, 2.0 * t * t, epsilon = 1e-12);
    }
}

#[test]
fn non_finite_and_backward_samples_are_left_out_of_the_energy() {
    let samples = vec![
        sample(0.0, 1.0, 1.0),
        sample(0.5, f64::NAN, 1.0),
        sample(f64::INFINITY, 1.0, 1.0),
        sample(-1.0, 1.0, 1.0),
        sample(1.0, 1.0, 1.0),
    ];
    let curve = cumulative_energy(&samples);
    assert_eq!(curve.t_s, vec![0.0, 1.0]);
    assert_relative_eq!(curve.total_j(1), 2.0);
}

#[test]
fn padded_ranges_ignore_non_finite_values_and_widen_degenerate_spans() {
    assert_eq!(
        padded_range([f64::NAN, 1.0, 3.0], 0.0, 0.5),
        Some((0.0, 4.0))
    );
    assert_eq!(padded_range([2.0], 1.0, 0.0), Some((1.5, 2.5)));
    assert_eq!(padded_range([f64::NAN], 1.0, 0.0), None);
    assert_eq!(padded_range([-f64::MAX, f64::MAX], 1.0, 0.0), None);
}

#[test]
fn stage_2_costs_are_relative_to_the_first_feasible_entry() {
    let history = SegmentHistory {
        segment: 0,
        task: 0,
        kind: SegmentKind::PlatformMove,
        entries: vec![
            entry(0, 0.0, true),
            entry(1, 8.0, false),
            entry(2, 6.0, false),
        ],
    };
    assert_eq!(relative_costs(&history), vec![(1.0, 1.0), (2.0, 0.75)]);
    let never = SegmentHistory {
        entries: vec![entry(0, 0.0, true)],
        ..history
    };
    assert!(relative_costs(&never).is_empty());
}

#[test]
fn empty_inputs_render_a_valid_svg_saying_no_data() {
    let empty = ConvergenceHistory {
        stage1: vec![],
        segments: vec![],
    };
    for svg in [energy_over_time(&[]).unwrap(), convergence(&empty).unwrap()] {
        well_formed(&svg);
        assert!(svg.contains("no data"), "{svg}");
    }
    let (job, plan) = case1();
    let mut bare = plan.clone();
    bare.samples.clear();
    bare.stops.clear();
    let svg = top_view(job, &bare).unwrap();
    well_formed(&svg);
    assert!(svg.contains("no data"));
    assert!(
        energy_over_time(&[("bare", &bare)])
            .unwrap()
            .contains("no data")
    );
}

#[test]
fn non_finite_samples_and_costs_are_skipped() {
    let (job, plan) = case1();
    let mut broken = plan.clone();
    for s in broken.samples.iter_mut().step_by(7) {
        s.platform.x = f64::NAN;
        s.power_arm_w = f64::INFINITY;
    }
    broken.stops[0].platform.y = f64::NAN;
    broken.wheel_path_m = f64::NAN;
    well_formed(&top_view(job, &broken).unwrap());
    well_formed(&energy_over_time(&[("broken", &broken)]).unwrap());
    let history = ConvergenceHistory {
        stage1: vec![
            entry(0, f64::NAN, false),
            entry(1, 3.0, false),
            entry(2, f64::INFINITY, true),
        ],
        segments: vec![SegmentHistory {
            segment: 0,
            task: 0,
            kind: SegmentKind::TaskIn,
            entries: vec![entry(0, 2.0, false), entry(1, f64::NAN, false)],
        }],
    };
    well_formed(&convergence(&history).unwrap());
}

#[test]
fn a_penalized_stage_1_iteration_is_drawn_in_red() {
    let history = ConvergenceHistory {
        stage1: vec![
            entry(0, 0.0, true),
            entry(1, 30.0, false),
            entry(2, 25.0, false),
        ],
        segments: vec![],
    };
    let svg = convergence(&history).unwrap();
    let doc = well_formed(&svg);
    let red = style::hex(style::PENALIZED);
    let dots = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some(red.as_str()))
        .count();
    // One for the penalized iteration, one in the legend.
    assert_eq!(dots, 2);
    assert!(svg.contains("stage 2: no data"));
}
