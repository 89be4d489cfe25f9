//! The SVG plots of real plans: the benchmark plan of thesis case 1 and an optimized plan of
//! case 3 (20 iterations). Each SVG is parsed as XML and checked for its elements, labels,
//! legend and geometry.

use crate::plan_fixtures;

use mmplan::job::Job;
use mmplan::planning::{OptimizedPlan, Plan, plan_benchmark, plan_optimized};
use mmplan::plots::{convergence, cumulative_energy, energy_over_time, top_view};
use plan_fixtures::{benchmark_case_1, optimized_case_3_job};
use roxmltree::{Document, Node};
use std::sync::OnceLock;

fn case1() -> &'static (Job, Plan) {
    static CASE: OnceLock<(Job, Plan)> = OnceLock::new();
    CASE.get_or_init(benchmark_case_1)
}

fn case3() -> &'static (Job, Plan, OptimizedPlan) {
    static CASE: OnceLock<(Job, Plan, OptimizedPlan)> = OnceLock::new();
    CASE.get_or_init(|| {
        let job = optimized_case_3_job();
        let benchmark = plan_benchmark(&job).unwrap();
        let optimized = plan_optimized(&job, crate::shared_maps::control()).unwrap();
        (job, benchmark, optimized)
    })
}

fn parse(svg: &str) -> Document<'_> {
    Document::parse(svg).expect("the SVG is well-formed XML")
}

fn view_box(doc: &Document<'_>) -> [f64; 4] {
    let v: Vec<f64> = doc
        .root_element()
        .attribute("viewBox")
        .unwrap()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    [v[0], v[1], v[2], v[3]]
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

/// Polylines stroked in `colour` with more than `min_points` points.
fn polylines<'a>(doc: &'a Document<'a>, colour: &str, min_points: usize) -> Vec<Node<'a, 'a>> {
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(colour))
        .filter(|n| points(n).len() > min_points)
        .collect()
}

fn texts(doc: &Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

fn has_text(doc: &Document<'_>, wanted: &str) -> bool {
    texts(doc).iter().any(|t| t.contains(wanted))
}

fn attr(node: &Node<'_, '_>, name: &str) -> f64 {
    node.attribute(name).unwrap().parse().unwrap()
}

fn check_top_view(job: &Job, plan: &Plan) {
    let svg = top_view(job, plan).unwrap();
    let doc = parse(&svg);
    // One closed 5-point outline per stop, four wheel paths, one centre path.
    let stops = polylines(&doc, "#282828", 2);
    assert_eq!(stops.len(), plan.stops.len());
    assert!(stops.iter().all(|n| points(n).len() == 5));
    assert_eq!(polylines(&doc, "#1E50DC", 2).len(), 4);
    assert_eq!(polylines(&doc, "#009628", 2).len(), 1);
    for (i, _) in job.tasks().iter().enumerate() {
        assert!(has_text(&doc, &format!("T{}", i + 1)));
    }
    for label in [
        "x [m]",
        "y [m]",
        "centre path",
        "wheel paths",
        "platform at stop",
    ] {
        assert!(has_text(&doc, label), "missing text {label:?}");
    }
    // The walls (the large grey rectangles) lie inside the viewBox and are drawn to scale
    // with equal pixels per metre along x and y.
    let [vx, vy, vw, vh] = view_box(&doc);
    let walls: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill") == Some("#6E6E6E"))
        .filter(|n| attr(n, "width").max(attr(n, "height")) > 50.0)
        .collect();
    assert_eq!(walls.len(), 4);
    let left = walls.iter().map(|n| attr(n, "x")).fold(f64::MAX, f64::min);
    let top = walls.iter().map(|n| attr(n, "y")).fold(f64::MAX, f64::min);
    let right = walls
        .iter()
        .map(|n| attr(n, "x") + attr(n, "width"))
        .fold(f64::MIN, f64::max);
    let bottom = walls
        .iter()
        .map(|n| attr(n, "y") + attr(n, "height"))
        .fold(f64::MIN, f64::max);
    assert!(left >= vx && top >= vy && right <= vx + vw && bottom <= vy + vh);
    let w = job.workspace();
    let t = 2.0 * w.wall_thickness_m();
    let px_per_m_x = (right - left) / (w.width_x_m() + t);
    let px_per_m_y = (bottom - top) / (w.depth_y_m() + t);
    assert!(
        (px_per_m_x / px_per_m_y - 1.0).abs() < 0.01,
        "x {px_per_m_x} px/m, y {px_per_m_y} px/m"
    );
    // Deterministic: the same input gives the same bytes.
    assert_eq!(svg, top_view(job, plan).unwrap());
}

#[test]
fn the_top_view_of_the_case_1_benchmark_shows_every_stop_and_the_wheel_paths_to_scale() {
    let (job, plan) = case1();
    check_top_view(job, plan);
}

#[test]
fn the_top_view_of_an_optimized_case_3_plan_shows_its_obstacles_and_stops() {
    let (job, _, optimized) = case3();
    check_top_view(job, &optimized.plan);
    let doc_text = top_view(job, &optimized.plan).unwrap();
    let doc = parse(&doc_text);
    // Each obstacle: a filled polygon and its outline.
    let outlines = polylines(&doc, "#8C5A32", 2);
    assert_eq!(outlines.len(), job.obstacles().len());
}

#[test]
fn the_energy_plot_compares_benchmark_and_optimized_with_a_legend() {
    let (_, benchmark, optimized) = case3();
    let plans = [("benchmark", benchmark), ("optimized", &optimized.plan)];
    let svg = energy_over_time(&plans).unwrap();
    let doc = parse(&svg);
    for label in [
        "time [s]",
        "energy [J]",
        "arm",
        "platform",
        "total",
        "benchmark",
        "optimized",
    ] {
        assert!(has_text(&doc, label), "missing text {label:?}");
    }
    // Arm, platform and total per plan; the optimized plan's lines dashed.
    for colour in ["#C82828", "#1E50DC", "#141414"] {
        let lines = polylines(&doc, colour, 2);
        assert_eq!(lines.len(), 2, "{colour}");
        let dashed = lines
            .iter()
            .filter(|n| n.attribute("stroke-dasharray").is_some());
        assert_eq!(dashed.count(), 1, "{colour}");
    }
    assert!(
        !svg.contains("\"#01"),
        "a dash marker colour was left in the SVG"
    );
    assert_eq!(svg, energy_over_time(&plans).unwrap());
}

#[test]
fn the_cumulated_energy_ends_at_the_plan_energy() {
    // The plan integrates |p| per actuator with sign changes split (4.32); the trapezoid
    // over the summed powers agrees to a fraction of a per cent.
    for plan in [&case1().1, &case3().2.plan] {
        let curve = cumulative_energy(&plan.samples);
        let last = curve.t_s.len() - 1;
        let (arm, platform) = (curve.arm_j[last], curve.platform_j[last]);
        assert!((arm / plan.energy.arm_j - 1.0).abs() < 0.01, "arm {arm} J");
        assert!(
            (platform / plan.energy.platform_j - 1.0).abs() < 0.01,
            "platform {platform} J"
        );
        assert!(curve.arm_j.windows(2).all(|w| w[1] >= w[0]));
    }
}

#[test]
fn the_convergence_plot_draws_stage_1_and_one_line_per_segment() {
    let (_, _, optimized) = case3();
    let history = &optimized.history;
    let svg = convergence(history).unwrap();
    let doc = parse(&svg);
    for label in [
        "iteration",
        "best cost (4.17) [m]",
        "energy / first feasible energy",
    ] {
        assert!(has_text(&doc, label), "missing text {label:?}");
    }
    for name in [
        "platform move",
        "arm to task",
        "task in",
        "task out",
        "arm to rest",
    ] {
        assert!(has_text(&doc, name), "missing legend entry {name:?}");
    }
    // Stage 1: one line through the feasible best costs.
    let stage1 = polylines(&doc, "#142878", 2);
    assert_eq!(stage1.len(), 1);
    let feasible_entries = history.stage1.iter().filter(|e| !e.penalized).count();
    assert!(feasible_entries > 2);
    assert_eq!(points(&stage1[0]).len(), feasible_entries);
    let segment_colours = ["#009628", "#1E50DC", "#E67800", "#9632B4", "#C82828"];
    let segment_lines: usize = segment_colours
        .iter()
        .map(|c| polylines(&doc, c, 2).len())
        .sum();
    assert_eq!(segment_lines, history.segments.len());
    let penalized = history.stage1.iter().filter(|e| e.penalized).count();
    let red_dots = doc
        .descendants()
        .filter(|n| n.has_tag_name("circle") && n.attribute("fill") == Some("#DC1414"))
        .count();
    assert_eq!(red_dots, penalized + usize::from(penalized > 0));
    assert_eq!(svg, convergence(history).unwrap());
}
