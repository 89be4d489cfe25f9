//! The energy–cycle-time curve of a plan: for each takt time the least energy found on the
//! plan's paths, with the plan's own point and the benchmark's.

use super::legend::{self, Item, Swatch};
use super::{PlotError, draw_title, msg, render_svg, style};
use crate::planning::ParetoCurve;
use plotters::prelude::*;

const SIZE_PX: (u32, u32) = (960, 560);
const TITLE_PX: u32 = 40;

/// Render `curve` as SVG text.
pub fn pareto(curve: &ParetoCurve) -> Result<String, PlotError> {
    let title = "Energy against cycle time";
    let mut points: Vec<(f64, f64)> = curve
        .points
        .iter()
        .map(|p| (p.cycle_time_s, p.energy_j))
        .filter(|(t, e)| t.is_finite() && e.is_finite())
        .collect();
    if points.is_empty() {
        return super::no_data_svg("pareto", title);
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let plan = (curve.plan_duration_s, curve.plan_energy_j);
    let benchmark = curve.benchmark_duration_s.zip(curve.benchmark_energy_j);
    let all = points.iter().chain([&plan]).chain(benchmark.as_ref());
    let (t_max, e_max) = all
        .filter(|(t, e)| t.is_finite() && e.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), (t, e)| (a.max(*t), b.max(*e)));
    let x_range = 0.0..(t_max * 1.05).max(1.0);
    let y_range = 0.0..(e_max * 1.05).max(1.0);
    let mut items = vec![
        Item::new(
            Swatch::Line(style::TOTAL, 2),
            "least energy for the takt time",
        ),
        Item::new(Swatch::Dot(style::ARM), "this plan"),
    ];
    if benchmark.is_some() {
        items.push(Item::new(Swatch::Dot(style::PLATFORM), "benchmark"));
    }
    let legend_px = legend::height(&items, SIZE_PX.0);
    render_svg("pareto", (SIZE_PX.0, SIZE_PX.1 + legend_px), |root| {
        let (top, rest) = root.split_vertically(TITLE_PX);
        let (chart_area, legend_area) = rest.split_vertically(SIZE_PX.1 - TITLE_PX);
        draw_title(&top, title)?;
        let mut chart = ChartBuilder::on(&chart_area)
            .margin(16)
            .x_label_area_size(46)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range, y_range)
            .map_err(msg)?;
        style::draw_mesh(
            chart
                .configure_mesh()
                .x_desc("cycle time [s]")
                .y_desc("energy [J]"),
            13,
        )?;
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                style::TOTAL.stroke_width(2),
            ))
            .map_err(msg)?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, style::TOTAL.filled())),
            )
            .map_err(msg)?;
        if plan.0.is_finite() && plan.1.is_finite() {
            chart
                .draw_series([Circle::new(plan, 7, style::ARM.filled())])
                .map_err(msg)?;
        }
        if let Some(b) = benchmark.filter(|(t, e)| t.is_finite() && e.is_finite()) {
            chart
                .draw_series([Circle::new(b, 7, style::PLATFORM.filled())])
                .map_err(msg)?;
        }
        legend::draw(&legend_area, &items)
    })
}
