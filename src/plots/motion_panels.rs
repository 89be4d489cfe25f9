//! The panels of the motion plot: the joint rates with their limits at ±, and a pair of
//! platform magnitudes on a left and a right axis with their limits; every panel on the same
//! time axis with the segment boundaries marked, so that panels stacked on one another line
//! up.

use super::motion_curves::{Curve, peak};
use super::{Area, msg, style};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;

/// Height of the time axis' labels below the lowest panel [px].
pub(super) const X_LABEL_PX: u32 = 44;
const Y_LABEL_PX: u32 = 70;
const MARGIN_PX: u32 = 10;
/// The line style (in [`style::DASHES`]) of a limit line.
pub(super) const LIMIT_STYLE: usize = 1;
/// Space above the largest value or limit, as a fraction of it.
const HEADROOM: f64 = 0.08;

/// One plotted quantity: its curve, colour, stated limit (infinite: none) and the index that
/// tells its limit line's marker colour apart.
pub(super) struct Trace<'a> {
    pub(super) label: String,
    pub(super) unit: &'static str,
    pub(super) colour: RGBColor,
    pub(super) quantity: usize,
    pub(super) curve: &'a Curve,
    pub(super) limit: f64,
}

impl<'a> Trace<'a> {
    pub(super) fn new(
        label: impl Into<String>,
        unit: &'static str,
        colour: RGBColor,
        quantity: usize,
        curve: &'a Curve,
        limit: f64,
    ) -> Self {
        Trace {
            label: label.into(),
            unit,
            colour,
            quantity,
            curve,
            limit,
        }
    }

    pub(super) fn limit_colour(&self) -> RGBColor {
        style::stroke_colour(self.colour, LIMIT_STYLE, self.quantity)
    }

    /// The top of an axis that shows the curve and its limit.
    fn extent(&self) -> f64 {
        let limit = if self.limit.is_finite() {
            self.limit
        } else {
            0.0
        };
        peak(self.curve).max(limit)
    }
}

/// `0..(1 + HEADROOM)·top`, or `0..1` when `top` is not positive.
fn axis_top(top: f64) -> f64 {
    if top > 0.0 && top.is_finite() {
        (1.0 + HEADROOM) * top
    } else {
        1.0
    }
}

/// What every panel shares: the time axis and the segment boundaries on it.
pub(super) struct Panel<'a> {
    pub(super) time: Range<f64>,
    pub(super) boundaries: &'a [f64],
}

impl Panel<'_> {
    /// A chart on `area` with the value range `y`; only the lowest panel labels the time axis.
    fn chart<'a, 'b>(
        &self,
        area: &'a Area<'b>,
        caption: &str,
        y: Range<f64>,
        time_labels: bool,
    ) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String>
    {
        ChartBuilder::on(area)
            .caption(caption, style::font(15))
            .margin(MARGIN_PX)
            .x_label_area_size(if time_labels { X_LABEL_PX } else { 0 })
            .y_label_area_size(Y_LABEL_PX)
            .right_y_label_area_size(Y_LABEL_PX)
            .build_cartesian_2d(self.time.clone(), y)
            .map_err(msg)
    }

    /// Light vertical lines at the segment boundaries, across `y`.
    fn draw_boundaries<DB: DrawingBackend>(
        &self,
        chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        y: &Range<f64>,
    ) -> Result<(), String> {
        for &t in self.boundaries {
            chart
                .draw_series(LineSeries::new(
                    [(t, y.start), (t, y.end)],
                    style::BOUNDARY.stroke_width(1),
                ))
                .map_err(msg)?;
        }
        Ok(())
    }

    /// The signed joint rates, each with its limit at ±.
    pub(super) fn draw_joints(&self, area: &Area<'_>, joints: &[Trace<'_>]) -> Result<(), String> {
        let top = axis_top(joints.iter().map(Trace::extent).fold(0.0, f64::max));
        let y = -top..top;
        // A secondary coordinate system that is never drawn takes the right label area, which
        // stays empty: the plotting area lines up with the panels below.
        let mut chart = self
            .chart(area, "joint rates", y.clone(), false)?
            .set_secondary_coord(self.time.clone(), y.clone());
        style::draw_mesh(chart.configure_mesh().y_desc("joint rate q̇ [rad/s]"), 13)?;
        self.draw_boundaries(&mut chart, &y)?;
        let (t0, t1) = (self.time.start, self.time.end);
        for joint in joints.iter().filter(|j| j.limit.is_finite()) {
            for level in [joint.limit, -joint.limit] {
                chart
                    .draw_series(LineSeries::new(
                        [(t0, level), (t1, level)],
                        joint.limit_colour().stroke_width(2),
                    ))
                    .map_err(msg)?;
            }
        }
        for joint in joints {
            chart
                .draw_series(LineSeries::new(
                    joint.curve.iter().copied(),
                    joint.colour.stroke_width(2),
                ))
                .map_err(msg)?;
        }
        Ok(())
    }

    /// Two magnitudes with different units: `left` on the left axis, `right` on the right.
    pub(super) fn draw_pair(
        &self,
        area: &Area<'_>,
        caption: &str,
        [left, right]: [&Trace<'_>; 2],
        time_labels: bool,
    ) -> Result<(), String> {
        let y = 0.0..axis_top(left.extent());
        let y2 = 0.0..axis_top(right.extent());
        let chart = self.chart(area, caption, y.clone(), time_labels)?;
        let mut chart = chart.set_secondary_coord(self.time.clone(), y2.clone());
        let left_desc = format!("{} [{}]", left.label, left.unit);
        let right_desc = format!("{} [{}]", right.label, right.unit);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(left_desc);
        if time_labels {
            mesh.x_desc("time [s]");
        }
        style::draw_mesh(&mut mesh, 13)?;
        chart
            .configure_secondary_axes()
            .y_desc(right_desc)
            .label_style(style::font(13))
            .axis_desc_style(style::font(15))
            .draw()
            .map_err(msg)?;
        self.draw_boundaries(&mut chart, &y)?;
        let (t0, t1) = (self.time.start, self.time.end);
        if left.limit.is_finite() {
            chart
                .draw_series(LineSeries::new(
                    [(t0, left.limit), (t1, left.limit)],
                    left.limit_colour().stroke_width(2),
                ))
                .map_err(msg)?;
        }
        if right.limit.is_finite() {
            chart
                .draw_secondary_series(LineSeries::new(
                    [(t0, right.limit), (t1, right.limit)],
                    right.limit_colour().stroke_width(2),
                ))
                .map_err(msg)?;
        }
        chart
            .draw_series(LineSeries::new(
                left.curve.iter().copied(),
                left.colour.stroke_width(2),
            ))
            .map_err(msg)?;
        chart
            .draw_secondary_series(LineSeries::new(
                right.curve.iter().copied(),
                right.colour.stroke_width(2),
            ))
            .map_err(msg)?;
        Ok(())
    }
}
