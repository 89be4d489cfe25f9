//! SVG renderings of a plan (the dashboard's pictures and the plot downloads), drawn with
//! `plotters`' SVG backend: pure functions from plans to SVG text, no I/O.
//!
//! - [`top_view`]: the workspace seen from above with walls, obstacles, tasks, the platform
//!   footprint at every stop and the centre and wheel paths (the thesis' Figure 5.4);
//! - [`energy_over_time`]: cumulative energy of the arm, the platform and both, for one or
//!   more plans (Figures 5.5–5.6);
//! - [`convergence`]: the optimizer's convergence per stage and per segment (Figures 5.3,
//!   5.9);
//! - [`pareto`]: the energy–cycle-time curve with the plan's and the benchmark's points;
//! - [`motion`]: joint rates, platform speed and acceleration over time with the robot's
//!   stated limits.
//!
//! Every function skips non-finite points, renders "no data" for empty input, and is
//! deterministic: the same input gives the same bytes. Text is written as SVG `<text>`
//! elements (plotters without its font features estimates text sizes, so no system font
//! library is needed; the viewer picks a sans-serif font).

mod convergence;
mod energy;
mod legend;
mod motion;
mod motion_curves;
mod motion_panels;
mod pareto;
mod scene;
mod style;
mod top_view;

pub use convergence::convergence;
pub use energy::{EnergyCurve, cumulative_energy, energy_over_time};
pub use motion::motion;
pub use motion_curves::{Curve, MotionCurves, peak};
pub use pareto::pareto;
pub use scene::world_xy_m;
pub use top_view::top_view;

use plotters::coord::Shift;
use plotters::prelude::*;
use style::msg;

/// A plot could not be drawn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend reported an error (plotters' message).
    #[error("drawing the {plot} plot failed: {message}")]
    Drawing { plot: &'static str, message: String },
}

/// The drawing area every plot draws on.
pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Render `draw` onto a `width × height` px SVG canvas and return the SVG text.
pub(crate) fn render_svg(
    plot: &'static str,
    (width, height): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), String>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        let fail = |message: String| PlotError::Drawing { plot, message };
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        draw(&root).map_err(fail)?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok(svg)
}

/// An SVG of `width × height` px with `title` and the words "no data" in its middle.
pub(crate) fn no_data_svg(plot: &'static str, title: &str) -> Result<String, PlotError> {
    let size = (640, 360);
    render_svg(plot, size, |root| {
        draw_title(root, title)?;
        let centre = (size.0 as i32 / 2, size.1 as i32 / 2);
        root.draw(&Text::new(
            "no data",
            centre,
            style::font(24).pos(style::centred()),
        ))
        .map_err(msg)
    })
}

/// The plot's title, centred at the top.
pub(crate) fn draw_title(area: &Area<'_>, title: &str) -> Result<(), String> {
    let (w, _) = area.dim_in_pixel();
    let pos = style::centred_top();
    area.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, 8),
        style::font(20).pos(pos),
    ))
    .map_err(msg)
}

/// `[min, max]` of the finite values, widened to a span of at least `min_span` around
/// their middle and padded by `pad` of the span on both sides; `None` if none is finite
/// or the range overflows.
pub(crate) fn padded_range(
    values: impl IntoIterator<Item = f64>,
    min_span: f64,
    pad: f64,
) -> Option<(f64, f64)> {
    let (lo, hi) =
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc: Option<(f64, f64)>, v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
            })?;
    let (mut lo, mut hi) = (lo, hi);
    if hi - lo < min_span {
        let mid = 0.5 * (lo + hi);
        lo = mid - 0.5 * min_span;
        hi = mid + 0.5 * min_span;
    }
    let extra = pad * (hi - lo);
    let range = (lo - extra, hi + extra);
    (range.0.is_finite() && range.1.is_finite()).then_some(range)
}

#[cfg(test)]
mod motion_tests;
#[cfg(test)]
mod tests;
