//! The optimizer's convergence (the thesis' Figures 5.3 and 5.9): stage 1's best cost (4.17)
//! per iteration, and per stage-2 segment the best energy relative to the segment's first
//! feasible one, one line per segment coloured by segment kind.

use super::legend::{self, Item, Swatch};
use super::{Area, PlotError, draw_title, msg, padded_range, render_svg, style};
use crate::optimize::HistoryEntry;
use crate::planning::optimized::{ConvergenceHistory, SegmentHistory};
use plotters::prelude::*;

const PANEL_PX: (u32, u32) = (560, 460);
const TITLE_PX: u32 = 40;

/// Stage 1: the feasible best costs `(iteration, cost)`, and the iterations whose best was
/// still penalized (Figure 5.3's red; their cost function is the penalty, far off scale).
fn stage1_points(entries: &[HistoryEntry]) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut feasible = Vec::new();
    let mut penalized = Vec::new();
    for e in entries {
        let it = e.iteration as f64;
        if e.penalized {
            penalized.push(it);
        } else if e.best_cost.is_finite() {
            feasible.push((it, e.best_cost));
        }
    }
    (feasible, penalized)
}

/// Stage 2: `(iteration, best cost / first feasible best cost)` of one segment; nothing
/// before the first feasible entry, nothing if its cost is zero or not finite.
pub(crate) fn relative_costs(history: &SegmentHistory) -> Vec<(f64, f64)> {
    let mut feasible = history.entries.iter().filter(|e| !e.penalized);
    let Some(first) = feasible.next() else {
        return Vec::new();
    };
    let reference = first.best_cost;
    if !(reference.is_finite() && reference != 0.0) {
        return Vec::new();
    }
    std::iter::once(first)
        .chain(feasible)
        .map(|e| (e.iteration as f64, e.best_cost / reference))
        .filter(|(_, r)| r.is_finite())
        .collect()
}

/// Render both stages' convergence as SVG text, stage 1 left and stage 2 right.
pub fn convergence(history: &ConvergenceHistory) -> Result<String, PlotError> {
    let (feasible, penalized) = stage1_points(&history.stage1);
    let segments: Vec<(&SegmentHistory, Vec<(f64, f64)>)> = history
        .segments
        .iter()
        .map(|s| (s, relative_costs(s)))
        .collect();
    let any_segment = segments.iter().any(|(_, p)| !p.is_empty());
    let title = "Optimizer convergence";
    if feasible.is_empty() && penalized.is_empty() && !any_segment {
        return super::no_data_svg("convergence", title);
    }
    let items = legend_items(&penalized, &segments);
    let width = 2 * PANEL_PX.0;
    let legend_px = legend::height(&items, width);
    render_svg("convergence", (width, PANEL_PX.1 + legend_px), |root| {
        let (top, rest) = root.split_vertically(TITLE_PX);
        let (panels, legend_area) = rest.split_vertically(PANEL_PX.1 - TITLE_PX);
        draw_title(&top, title)?;
        let (left, right) = panels.split_horizontally(PANEL_PX.0);
        draw_stage1(&left, &feasible, &penalized)?;
        draw_stage2(&right, &segments)?;
        legend::draw(&legend_area, &items)
    })
}

fn legend_items(penalized: &[f64], segments: &[(&SegmentHistory, Vec<(f64, f64)>)]) -> Vec<Item> {
    let mut items = vec![Item::new(
        Swatch::Line(style::FEASIBLE, 2),
        "stage 1 best cost",
    )];
    if !penalized.is_empty() {
        items.push(Item::new(
            Swatch::Dot(style::PENALIZED),
            "stage 1 penalized (infeasible best, off scale)",
        ));
    }
    for kind in style::KINDS {
        if segments
            .iter()
            .any(|(s, p)| s.kind == kind && !p.is_empty())
        {
            items.push(Item::new(
                Swatch::Line(style::kind_colour(kind), 2),
                style::kind_name(kind),
            ));
        }
    }
    items
}

/// Iterations are whole numbers; a tick between two is labelled with one decimal.
fn iteration_label(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

fn panel_note(area: &Area<'_>, text: &str) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        text.to_string(),
        (w as i32 / 2, h as i32 / 2),
        style::font(18).pos(style::centred()),
    ))
    .map_err(msg)
}

fn draw_stage1(area: &Area<'_>, feasible: &[(f64, f64)], penalized: &[f64]) -> Result<(), String> {
    if feasible.is_empty() && penalized.is_empty() {
        return panel_note(area, "stage 1: no data");
    }
    let iterations = feasible
        .iter()
        .map(|p| p.0)
        .chain(penalized.iter().copied());
    let (x0, x1) = padded_range(iterations.chain([0.0]), 1.0, 0.0).unwrap_or((0.0, 1.0));
    let (y0, y1) = padded_range(feasible.iter().map(|p| p.1), 1e-3, 0.08).unwrap_or((0.0, 1.0));
    let mut chart = ChartBuilder::on(area)
        .caption("stage 1: stops and paths", style::font(16))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(msg)?;
    style::draw_mesh(
        chart
            .configure_mesh()
            .x_desc("iteration")
            .x_label_formatter(&iteration_label)
            .y_desc("best cost (4.17) [m]"),
        12,
    )?;
    chart
        .draw_series(LineSeries::new(
            feasible.to_vec(),
            style::FEASIBLE.stroke_width(2),
        ))
        .map_err(msg)?;
    // Penalized iterations: red dots along the top edge (their value is the penalty).
    let top = y1 - 0.03 * (y1 - y0);
    chart
        .draw_series(
            penalized
                .iter()
                .map(|&it| Circle::new((it, top), 3, style::PENALIZED.filled())),
        )
        .map_err(msg)?;
    Ok(())
}

fn draw_stage2(
    area: &Area<'_>,
    segments: &[(&SegmentHistory, Vec<(f64, f64)>)],
) -> Result<(), String> {
    if segments.iter().all(|(_, p)| p.is_empty()) {
        return panel_note(area, "stage 2: no data");
    }
    let all = || segments.iter().flat_map(|(_, p)| p.iter());
    let (x0, x1) = padded_range(all().map(|p| p.0).chain([0.0]), 1.0, 0.0).unwrap_or((0.0, 1.0));
    let (y0, y1) = padded_range(all().map(|p| p.1).chain([1.0]), 1e-3, 0.06).unwrap_or((0.0, 1.0));
    let mut chart = ChartBuilder::on(area)
        .caption("stage 2: energy per segment", style::font(16))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(msg)?;
    style::draw_mesh(
        chart
            .configure_mesh()
            .x_desc("iteration")
            .x_label_formatter(&iteration_label)
            .y_desc("energy / first feasible energy")
            .y_label_formatter(&|v| format!("{v:.2}")),
        12,
    )?;
    for (segment, points) in segments {
        let colour = style::kind_colour(segment.kind);
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(msg)?;
    }
    Ok(())
}
