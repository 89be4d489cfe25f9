//! The workspace from above (the thesis' Figure 5.4): walls, box obstacles, tasks with their
//! approach arrows, the platform footprint and arm base at the start and at every stop, the
//! centre path (green) and the four wheel paths (blue), with equal scaling on both axes.

use super::legend::{self, Item, Swatch};
use super::scene::{PlatformMark, Scene, Xy};
use super::{PlotError, draw_title, msg, padded_range, render_svg, style};
use crate::job::{Job, PlannerKind};
use crate::planning::Plan;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The larger side of the plotting area [px].
const PLOT_PX: f64 = 820.0;
const TITLE_PX: u32 = 40;
const MARGIN_PX: u32 = 14;
const X_LABEL_PX: u32 = 46;
const Y_LABEL_PX: u32 = 60;
/// Space around the drawn geometry [m].
const PAD_M: f64 = 0.15;

/// Render the top view of `plan` for `job` as SVG text.
pub fn top_view(job: &Job, plan: &Plan) -> Result<String, PlotError> {
    let scene = Scene::new(job, plan);
    let points = scene.points();
    let ((x0, x1), (y0, y1)) = match (
        padded_range(points.iter().map(|p| p.0), 0.5, 0.0),
        padded_range(points.iter().map(|p| p.1), 0.5, 0.0),
    ) {
        (Some(x), Some(y)) => (x, y),
        _ => return super::no_data_svg("top view", "Top view"),
    };
    // Equal scaling: one scale for both axes, the plot sized to the padded extents.
    let (dx, dy) = (x1 - x0 + 2.0 * PAD_M, y1 - y0 + 2.0 * PAD_M);
    let px_per_m = (PLOT_PX / dx).min(PLOT_PX / dy);
    let (plot_w, plot_h) = ((dx * px_per_m).round(), (dy * px_per_m).round());
    // Ranges that span the rounded plot exactly, centred on the geometry.
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * plot_w / px_per_m, 0.5 * plot_h / px_per_m);
    let x_range = (cx - hx)..(cx + hx);
    let y_range = (cy - hy)..(cy + hy);

    let width = plot_w as u32 + 2 * MARGIN_PX + Y_LABEL_PX;
    let items = legend_items(plan);
    let legend_px = legend::height(&items, width);
    let chart_px = plot_h as u32 + 2 * MARGIN_PX + X_LABEL_PX;
    let height = TITLE_PX + chart_px + legend_px;
    render_svg("top view", (width, height), |root| {
        let (title, rest) = root.split_vertically(TITLE_PX);
        let (chart_area, legend_area) = rest.split_vertically(chart_px);
        draw_title(&title, &title_text(plan))?;
        let mut chart = ChartBuilder::on(&chart_area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABEL_PX)
            .y_label_area_size(Y_LABEL_PX)
            .build_cartesian_2d(x_range, y_range)
            .map_err(msg)?;
        style::draw_mesh(
            chart
                .configure_mesh()
                .x_desc("x [m]")
                .y_desc("y [m]")
                .x_label_formatter(&|v| format!("{v:.1}"))
                .y_label_formatter(&|v| format!("{v:.1}")),
            13,
        )?;
        draw_scene(&mut chart, &scene)?;
        legend::draw(&legend_area, &items)
    })
}

fn title_text(plan: &Plan) -> String {
    let planner = match plan.planner {
        PlannerKind::Benchmark => "benchmark",
        PlannerKind::Optimized => "optimized",
    };
    let mut title = format!("Top view, {planner} plan");
    if plan.wheel_path_m.is_finite() {
        title.push_str(&format!(": wheel paths {:.2} m", plan.wheel_path_m));
    }
    title
}

fn legend_items(plan: &Plan) -> Vec<Item> {
    let mut items = vec![
        Item::new(Swatch::Line(style::CENTRE_PATH, 2), "centre path"),
        Item::new(Swatch::Line(style::WHEEL_PATH, 1), "wheel paths"),
        Item::new(
            Swatch::Box(style::FOOTPRINT, Some((style::FOOTPRINT, 0.1))),
            "platform at stop",
        ),
        Item::new(Swatch::Dot(style::ARM_BASE), "arm base"),
        Item::new(Swatch::Box(style::START, None), "start"),
        Item::new(Swatch::Line(style::TASK, 2), "task and approach"),
        Item::new(
            Swatch::Box(style::OBSTACLE, Some((style::OBSTACLE, 0.6))),
            "obstacle",
        ),
        Item::new(Swatch::Box(style::WALL, Some((style::WALL, 1.0))), "wall"),
    ];
    if plan.samples.is_empty() {
        items.push(Item::new(
            Swatch::Dot(WHITE),
            "no data: the plan has no samples",
        ));
    }
    items
}

type Coords = Cartesian2d<RangedCoordf64, RangedCoordf64>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Coords>;
type PlotArea<'b> = DrawingArea<SVGBackend<'b>, Coords>;

fn closed(corners: &[Xy]) -> Vec<Xy> {
    let mut v = corners.to_vec();
    v.extend(corners.first());
    v
}

fn draw_scene(chart: &mut Chart<'_, '_>, scene: &Scene) -> Result<(), String> {
    let area = chart.plotting_area();
    for wall in &scene.walls {
        area.draw(&Rectangle::new(*wall, style::WALL.filled()))
            .map_err(msg)?;
    }
    area.draw(&Rectangle::new(scene.workspace, BLACK.stroke_width(1)))
        .map_err(msg)?;
    for corners in &scene.obstacles {
        area.draw(&Polygon::new(
            corners.to_vec(),
            style::OBSTACLE.mix(0.6).filled(),
        ))
        .map_err(msg)?;
        area.draw(&PathElement::new(
            closed(corners),
            style::OBSTACLE.stroke_width(1),
        ))
        .map_err(msg)?;
    }
    for path in &scene.wheel_paths {
        area.draw(&PathElement::new(
            path.clone(),
            style::WHEEL_PATH.stroke_width(1),
        ))
        .map_err(msg)?;
    }
    area.draw(&PathElement::new(
        scene.centre_path.clone(),
        style::CENTRE_PATH.stroke_width(2),
    ))
    .map_err(msg)?;
    if let Some(start) = &scene.start {
        draw_platform(area, start, style::START, "start", false)?;
    }
    if let Some(end) = &scene.end {
        draw_platform(area, end, style::START, "end", false)?;
    }
    for (task, stop) in &scene.stops {
        draw_platform(area, stop, style::FOOTPRINT, &format!("{}", task + 1), true)?;
    }
    for (i, task) in scene.tasks.iter().enumerate() {
        area.draw(&PathElement::new(
            vec![task.tail, task.point],
            style::TASK.stroke_width(2),
        ))
        .map_err(msg)?;
        area.draw(&Polygon::new(task.head.to_vec(), style::TASK.filled()))
            .map_err(msg)?;
        area.draw(
            &(EmptyElement::at(task.tail)
                + Text::new(
                    match scene.visits.get(i) {
                        // Served k-th: "T5 #2".
                        Some(k) => format!("T{} #{k}", i + 1),
                        None => format!("T{}", i + 1),
                    },
                    (9, -12),
                    style::font(13).color(&style::TASK),
                )),
        )
        .map_err(msg)?;
    }
    Ok(())
}

fn draw_platform(
    area: &PlotArea<'_>,
    mark: &PlatformMark,
    colour: RGBColor,
    label: &str,
    filled: bool,
) -> Result<(), String> {
    if filled {
        area.draw(&Polygon::new(
            mark.corners.to_vec(),
            colour.mix(0.1).filled(),
        ))
        .map_err(msg)?;
    }
    area.draw(&PathElement::new(
        closed(&mark.corners),
        colour.stroke_width(1),
    ))
    .map_err(msg)?;
    area.draw(&Circle::new(mark.arm_base, 4, style::ARM_BASE.filled()))
        .map_err(msg)?;
    area.draw(&Text::new(
        label.to_string(),
        mark.centre,
        style::font(12).color(&colour).pos(style::centred()),
    ))
    .map_err(msg)
}
