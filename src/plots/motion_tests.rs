use super::motion_curves::{MotionCurves, peak};
use super::{motion, style};
use crate::job::Job;
use crate::planning::{Plan, plan_benchmark};
use crate::robot::MotionLimits;
use approx::assert_relative_eq;
use nalgebra::Vector3;
use plotters::style::RGBColor;
use roxmltree::{Document, Node};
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

fn points(node: &Node<'_, '_>) -> Vec<(f64, f64)> {
    node.attribute("points")
        .unwrap_or("")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// The polylines stroked in `colour`, dashed or solid, in document order.
fn lines<'a>(doc: &'a Document<'a>, colour: RGBColor, dashed: bool) -> Vec<Vec<(f64, f64)>> {
    let colour = style::hex(colour);
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| n.attribute("stroke") == Some(colour.as_str()))
        .filter(|n| n.attribute("stroke-dasharray").is_some() == dashed)
        .map(|n| points(&n))
        .collect()
}

/// The one curve of `colour` (more than two points; legend swatches have two).
fn curve(doc: &Document<'_>, colour: RGBColor, panel: usize) -> Vec<(f64, f64)> {
    let curves: Vec<_> = lines(doc, colour, false)
        .into_iter()
        .filter(|p| p.len() > 2)
        .collect();
    curves[panel].clone()
}

/// A horizontal line's pixel row.
fn row(line: &[(f64, f64)]) -> f64 {
    assert!(line.iter().all(|p| p.1 == line[0].1), "{line:?}");
    line[0].1
}

/// The largest distance of a curve's points from pixel row `zero`.
fn peak_px(curve: &[(f64, f64)], zero: f64) -> f64 {
    curve.iter().fold(0.0, |m, p| m.max((p.1 - zero).abs()))
}

fn texts(doc: &Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text().map(|t| t.trim().to_string()))
        .collect()
}

/// The pixel row of value 0 in the lower panels `[speed, acceleration]`: the foot of their
/// segment boundary lines, which span each axis from 0 to its top.
fn zero_rows(doc: &Document<'_>, boundaries: usize) -> [f64; 2] {
    let all = lines(doc, style::BOUNDARY, false);
    let all: Vec<_> = all
        .iter()
        .filter(|l| l.len() == 2 && l[0].0 == l[1].0)
        .collect();
    assert_eq!(all.len(), 3 * boundaries, "boundaries in three panels");
    let foot = |panel: usize| {
        all[panel * boundaries][0]
            .1
            .max(all[panel * boundaries][1].1)
    };
    [foot(1), foot(2)]
}

#[test]
fn the_curves_are_the_joint_rates_and_the_platform_magnitudes_without_non_finite_samples() {
    let mut samples = vec![case1().1.samples[0]; 4];
    for (i, s) in samples.iter_mut().enumerate() {
        s.t_s = i as f64;
        s.platform_velocity = Vector3::new(3.0, -4.0, -0.5);
        s.platform_acceleration = Vector3::new(-0.6, 0.8, 2.0);
        s.qd[2] = -1.5;
    }
    samples[1].t_s = f64::NAN;
    samples[2].qd[2] = f64::INFINITY;
    samples.push(samples[0]); // back in time
    let curves = MotionCurves::of(&samples);
    assert_eq!(curves.joint_rate[2], vec![(0.0, -1.5), (3.0, -1.5)]);
    assert_eq!(curves.speed, vec![(0.0, 5.0), (2.0, 5.0), (3.0, 5.0)]);
    assert_eq!(curves.yaw_rate[0], (0.0, 0.5));
    assert_relative_eq!(curves.acceleration[0].1, 1.0);
    assert_eq!(curves.yaw_acceleration[2], (3.0, 2.0));
    assert_eq!(curves.end_s(), Some(3.0));
    assert_eq!(peak(&curves.joint_rate[2]), 1.5);
    assert_eq!(MotionCurves::of(&[]).end_s(), None);
}

#[test]
fn each_stated_limit_is_a_dashed_line_at_its_value_and_each_curve_peaks_at_the_samples_peak() {
    let (_, plan) = case1();
    let curves = MotionCurves::of(&plan.samples);
    // Limits above and below the peaks (a plan that breaks a limit is drawn as it is), with
    // two decimals as a data sheet states them.
    let round = |x: f64| (100.0 * x).ceil() / 100.0;
    let limits = MotionLimits {
        platform_speed_m_s: round(2.0 * peak(&curves.speed) + 0.1),
        platform_acceleration_m_s2: round(0.5 * peak(&curves.acceleration)),
        platform_yaw_rate_rad_s: round(1.5 * peak(&curves.yaw_rate) + 0.1),
        platform_yaw_acceleration_rad_s2: round(3.0 * peak(&curves.yaw_acceleration) + 0.1),
        joint_velocity_rad_s: std::array::from_fn(|i| {
            round((1.2 + 0.3 * i as f64) * peak(&curves.joint_rate[i]) + 0.05)
        }),
        ..MotionLimits::UNBOUNDED
    };
    let svg = motion(plan, &limits).unwrap();
    let doc = Document::parse(&svg).unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("inf"));

    // Joints: a line at +limit and one at −limit, around the zero row.
    for i in 0..6 {
        let colour = style::JOINTS[i];
        let dashed = lines(&doc, colour, true);
        assert_eq!(dashed.len(), 2, "joint {}: ±limit", i + 1);
        let (plus, minus) = (row(&dashed[0]), row(&dashed[1]));
        assert!(plus < minus, "+limit above −limit");
        let zero = 0.5 * (plus + minus);
        let px_per_rad_s = (zero - plus) / limits.joint_velocity_rad_s[i];
        let joint = curve(&doc, colour, 0);
        let drawn = peak_px(&joint, zero) / px_per_rad_s;
        let expected = peak(&curves.joint_rate[i]);
        assert!(
            (drawn - expected).abs() <= 3.0 / px_per_rad_s,
            "joint {}: drawn peak {drawn}, samples' {expected}",
            i + 1
        );
        // The limit spans the whole time axis, as the curve does.
        assert_eq!(dashed[0][0].0, joint[0].0);
        assert_eq!(dashed[0].last().unwrap().0, joint.last().unwrap().0);
    }

    // Platform: speed and acceleration in the translation colour, the yaw pair in the
    // rotation colour, one line each, measured from the zero row of their panel.
    let boundaries = plan.segments.len() - 1;
    let zeros = zero_rows(&doc, boundaries);
    for (colour, panel, curve_values, limit) in [
        (
            style::TRANSLATION,
            0,
            &curves.speed,
            limits.platform_speed_m_s,
        ),
        (
            style::TRANSLATION,
            1,
            &curves.acceleration,
            limits.platform_acceleration_m_s2,
        ),
        (
            style::ROTATION,
            0,
            &curves.yaw_rate,
            limits.platform_yaw_rate_rad_s,
        ),
        (
            style::ROTATION,
            1,
            &curves.yaw_acceleration,
            limits.platform_yaw_acceleration_rad_s2,
        ),
    ] {
        let dashed = lines(&doc, colour, true);
        assert_eq!(dashed.len(), 2, "one limit line per panel");
        let zero = zeros[panel];
        let px_per_unit = (zero - row(&dashed[panel])) / limit;
        let drawn = peak_px(&curve(&doc, colour, panel), zero) / px_per_unit;
        let expected = peak(curve_values);
        assert!(
            (drawn - expected).abs() <= 3.0 / px_per_unit,
            "drawn peak {drawn}, samples' {expected}"
        );
    }

    let labels = texts(&doc).join(" | ");
    assert!(!labels.contains("no limit stated"), "{labels}");
    assert!(labels.contains("stated limit") && labels.contains("segment boundary"));
    let speed = format!("platform speed: ≤ {} m/s", limits.platform_speed_m_s);
    assert!(labels.contains(&speed), "{labels}");
    let joint = format!("joint 3: ±{} rad/s", limits.joint_velocity_rad_s[2]);
    assert!(labels.contains(&joint), "{labels}");
}

#[test]
fn an_unbounded_robot_has_no_limit_line_and_the_legend_says_so_for_every_quantity() {
    let (job, plan) = case1();
    assert_eq!(job.robot().limits, MotionLimits::UNBOUNDED);
    let svg = motion(plan, &job.robot().limits).unwrap();
    let doc = Document::parse(&svg).unwrap();
    assert!(!svg.contains("stroke-dasharray"), "no dashed line");
    let labels = texts(&doc);
    let unbounded = labels.iter().filter(|t| t.ends_with(": no limit stated"));
    assert_eq!(unbounded.count(), 10, "{labels:?}");
    assert!(!labels.iter().any(|t| t == "stated limit"));
    // Only the stated ones are drawn.
    let one = MotionLimits {
        platform_yaw_rate_rad_s: 0.5,
        ..MotionLimits::UNBOUNDED
    };
    let svg = motion(plan, &one).unwrap();
    assert_eq!(
        svg.matches("stroke-dasharray").count(),
        2,
        "the line and its swatch"
    );
    assert_eq!(svg.matches("no limit stated").count(), 9);
    assert_eq!(svg, motion(plan, &one).unwrap(), "deterministic");
}

#[test]
fn a_plan_without_samples_says_no_data_and_broken_samples_are_skipped() {
    let (job, plan) = case1();
    let mut bare = plan.clone();
    bare.samples.clear();
    let svg = motion(&bare, &job.robot().limits).unwrap();
    Document::parse(&svg).unwrap();
    assert!(svg.contains("no data"));
    let mut broken = plan.clone();
    for s in broken.samples.iter_mut().step_by(5) {
        s.qd[0] = f64::NAN;
        s.platform_velocity.x = f64::INFINITY;
    }
    broken.samples[3].t_s = f64::NAN;
    broken.segments[1].start_s = f64::NAN;
    let svg = motion(&broken, &job.robot().limits).unwrap();
    Document::parse(&svg).unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
}
