//! Cumulative energy over time (the thesis' Figures 5.5–5.6): arm, platform and total for
//! one or more plans in one chart; colour tells the quantity, the line style the plan.

use super::legend::{self, Item, Swatch};
use super::{PlotError, draw_title, msg, render_svg, style};
use crate::planning::Plan;
use crate::trajectory::Sample;
use plotters::prelude::*;

/// Cumulative energy drawn up to each sample [J], with the sample times [s].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnergyCurve {
    pub t_s: Vec<f64>,
    pub arm_j: Vec<f64>,
    pub platform_j: Vec<f64>,
}

impl EnergyCurve {
    pub fn total_j(&self, i: usize) -> f64 {
        self.arm_j[i] + self.platform_j[i]
    }
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// Integrate the sampled power drawn by the arm (4.41) and the platform (4.35)+(4.37) with
/// the trapezoid rule, `E_k = E_{k−1} + (P_{k−1} + P_k)/2 · (t_k − t_{k−1})` — the discrete
/// form of (4.32). A sample with a non-finite time or power, or a time before the last
/// kept sample, is left out (the next interval spans the gap).
pub fn cumulative_energy(samples: &[Sample]) -> EnergyCurve {
    let mut curve = EnergyCurve::default();
    let mut last: Option<(f64, f64, f64)> = None;
    let (mut arm, mut platform) = (0.0, 0.0);
    for s in samples {
        let (t, pa, pp) = (s.t_s, s.power_arm_w, s.power_platform_w);
        if !(t.is_finite() && pa.is_finite() && pp.is_finite()) {
            continue;
        }
        if let Some((t0, pa0, pp0)) = last {
            let dt = t - t0;
            if dt < 0.0 {
                continue;
            }
            arm += 0.5 * (pa0 + pa) * dt;
            platform += 0.5 * (pp0 + pp) * dt;
        }
        last = Some((t, pa, pp));
        curve.t_s.push(t);
        curve.arm_j.push(arm);
        curve.platform_j.push(platform);
    }
    curve
}

const SIZE_PX: (u32, u32) = (960, 560);
const TITLE_PX: u32 = 40;

/// Render cumulative energy [J] over time [s] of `plans` (name, plan) as SVG text.
pub fn energy_over_time(plans: &[(&str, &Plan)]) -> Result<String, PlotError> {
    let curves: Vec<(&str, EnergyCurve)> = plans
        .iter()
        .map(|(name, plan)| (*name, cumulative_energy(&plan.samples)))
        .filter(|(_, c)| !c.is_empty())
        .collect();
    let title = "Cumulative energy over time";
    if curves.is_empty() {
        return super::no_data_svg("energy", title);
    }
    let t_max = curves
        .iter()
        .flat_map(|(_, c)| c.t_s.last())
        .fold(0.0, |a: f64, &b| a.max(b));
    let e_max = curves
        .iter()
        .flat_map(|(_, c)| (0..c.t_s.len()).map(|i| c.total_j(i)))
        .filter(|e| e.is_finite())
        .fold(0.0, f64::max);
    let x_range = 0.0..if t_max > 0.0 { t_max } else { 1.0 };
    let y_range = 0.0..if e_max > 0.0 { e_max * 1.05 } else { 1.0 };

    let items = legend_items(&curves);
    let legend_px = legend::height(&items, SIZE_PX.0);
    let (width, height) = (SIZE_PX.0, SIZE_PX.1 + legend_px);
    let mut dashed = Vec::new();
    let svg = render_svg("energy", (width, height), |root| {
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
                .x_desc("time [s]")
                .y_desc("energy [J]"),
            13,
        )?;
        for (index, (_, curve)) in curves.iter().enumerate() {
            for (quantity, real) in QUANTITIES.iter().map(|q| q.1).enumerate() {
                let colour = style::stroke_colour(real, index, quantity);
                dashed.push((index, quantity, real));
                let points = (0..curve.t_s.len())
                    .map(|i| (curve.t_s[i], value(curve, quantity, i)))
                    .filter(|(t, e)| t.is_finite() && e.is_finite());
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(msg)?;
            }
        }
        legend::draw(&legend_area, &items)
    })?;
    Ok(style::apply_dashes(&svg, &dashed))
}

/// (name, colour) of the plotted quantities, in drawing order.
const QUANTITIES: [(&str, RGBColor); 3] = [
    ("arm", style::ARM),
    ("platform", style::PLATFORM),
    ("total", style::TOTAL),
];

fn value(curve: &EnergyCurve, quantity: usize, i: usize) -> f64 {
    match quantity {
        0 => curve.arm_j[i],
        1 => curve.platform_j[i],
        _ => curve.total_j(i),
    }
}

fn legend_items(curves: &[(&str, EnergyCurve)]) -> Vec<Item> {
    let mut items: Vec<Item> = QUANTITIES
        .iter()
        .map(|(name, colour)| Item::new(Swatch::Line(*colour, 2), *name))
        .collect();
    for (index, (name, curve)) in curves.iter().enumerate() {
        let last = curve.t_s.len() - 1;
        let total = curve.total_j(last);
        let label = if total.is_finite() {
            format!("{name} ({total:.1} J)")
        } else {
            name.to_string()
        };
        // The total's stroke colour: a marker for dashed plans, fixed by `apply_dashes`.
        let colour = style::stroke_colour(style::TOTAL, index, 2);
        items.push(Item::new(Swatch::Line(colour, 2), label));
    }
    items
}
