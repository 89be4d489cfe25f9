//! Motion against time, to check a plan against the robot's data sheet: three panels on one
//! time axis — the joint rates q̇_i [rad/s] with each joint's stated velocity limit at ±, the
//! platform speed |(ẋ, ẏ)| [m/s] and yaw rate |θ̇| [rad/s], and the platform acceleration
//! |(ẍ, ÿ)| [m/s²] and yaw acceleration |θ̈| [rad/s²], each with its stated limit. A limit is
//! a dashed line in its curve's colour, drawn only where the robot document states it; the
//! legend gives every limit's value or says that none is stated. Light grey vertical lines
//! mark the boundaries between segments.

use super::legend::{self, Item, Swatch};
use super::motion_curves::{Curve, MotionCurves, peak};
use super::{Area, PlotError, draw_title, msg, render_svg, style};
use crate::job::PlannerKind;
use crate::planning::Plan;
use crate::robot::{MotionLimits, N_JOINTS};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;

const WIDTH_PX: u32 = 960;
const TITLE_PX: u32 = 40;
/// Height of one panel without the time axis' labels [px].
const PANEL_PX: u32 = 230;
const X_LABEL_PX: u32 = 44;
const Y_LABEL_PX: u32 = 70;
const MARGIN_PX: u32 = 10;
/// The line style (in [`style::DASHES`]) of a limit line.
const LIMIT_STYLE: usize = 1;
/// The marker quantity of the legend's "stated limit" swatch; curves use 0..10.
const LIMIT_SWATCH: usize = 10;
/// Space above the largest value or limit, as a fraction of it.
const HEADROOM: f64 = 0.08;

/// One plotted quantity: its curve, colour, stated limit (infinite: none) and the index that
/// tells its limit line's marker colour apart.
struct Trace<'a> {
    label: String,
    unit: &'static str,
    colour: RGBColor,
    quantity: usize,
    curve: &'a Curve,
    limit: f64,
}

impl Trace<'_> {
    fn limit_colour(&self) -> RGBColor {
        style::stroke_colour(self.colour, LIMIT_STYLE, self.quantity)
    }

    fn legend_item(&self) -> Item {
        let text = if self.limit.is_finite() {
            let sign = if self.quantity < N_JOINTS {
                "±"
            } else {
                "≤ "
            };
            format!(
                "{}: {sign}{} {}",
                self.label,
                significant(self.limit),
                self.unit
            )
        } else {
            format!("{}: no limit stated", self.label)
        };
        Item::new(Swatch::Line(self.colour, 2), text)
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

/// `value` with at most four significant digits, without trailing zeros.
fn significant(value: f64) -> String {
    let magnitude = value.abs().log10().floor();
    let decimals = if magnitude.is_finite() {
        (3.0 - magnitude).clamp(0.0, 12.0) as usize
    } else {
        0
    };
    let text = format!("{value:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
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

/// Render the motion of `plan` against `limits` as SVG text.
pub fn motion(plan: &Plan, limits: &MotionLimits) -> Result<String, PlotError> {
    let curves = MotionCurves::of(&plan.samples);
    let planner = match plan.planner {
        PlannerKind::Benchmark => "benchmark",
        PlannerKind::Optimized => "optimized",
    };
    let title = format!("Motion of the {planner} plan against the stated limits");
    let Some(end_s) = curves.end_s() else {
        return super::no_data_svg("motion", &title);
    };
    let time = 0.0..if end_s > 0.0 { end_s } else { 1.0 };
    let boundaries: Vec<f64> = plan
        .segments
        .iter()
        .skip(1)
        .map(|s| s.start_s)
        .filter(|&t| t > time.start && t < time.end)
        .collect();

    let joints: Vec<Trace<'_>> = (0..N_JOINTS)
        .map(|i| Trace {
            label: format!("joint {}", i + 1),
            unit: "rad/s",
            colour: style::JOINTS[i],
            quantity: i,
            curve: &curves.joint_rate[i],
            limit: limits.joint_velocity_rad_s[i],
        })
        .collect();
    let platform = |label: &str, unit, colour, quantity, curve, limit| Trace {
        label: label.to_string(),
        unit,
        colour,
        quantity,
        curve,
        limit,
    };
    let (translation, rotation) = (style::TRANSLATION, style::ROTATION);
    let speed = platform(
        "platform speed",
        "m/s",
        translation,
        6,
        &curves.speed,
        limits.platform_speed_m_s,
    );
    let yaw_rate = platform(
        "yaw rate",
        "rad/s",
        rotation,
        7,
        &curves.yaw_rate,
        limits.platform_yaw_rate_rad_s,
    );
    let acceleration = platform(
        "platform acceleration",
        "m/s²",
        translation,
        8,
        &curves.acceleration,
        limits.platform_acceleration_m_s2,
    );
    let yaw_acceleration = platform(
        "yaw acceleration",
        "rad/s²",
        rotation,
        9,
        &curves.yaw_acceleration,
        limits.platform_yaw_acceleration_rad_s2,
    );

    let traces: Vec<&Trace<'_>> = joints
        .iter()
        .chain([&speed, &yaw_rate, &acceleration, &yaw_acceleration])
        .collect();
    let any_limit = traces.iter().any(|t| t.limit.is_finite());
    let mut items: Vec<Item> = traces.iter().map(|t| t.legend_item()).collect();
    let limit_swatch = style::stroke_colour(style::LIMIT, LIMIT_STYLE, LIMIT_SWATCH);
    if any_limit {
        items.push(Item::new(Swatch::Line(limit_swatch, 2), "stated limit"));
    }
    if !boundaries.is_empty() {
        items.push(Item::new(
            Swatch::Line(style::BOUNDARY, 1),
            "segment boundary",
        ));
    }
    let legend_px = legend::height(&items, WIDTH_PX);
    let height = TITLE_PX + 3 * PANEL_PX + X_LABEL_PX + legend_px;

    let svg = render_svg("motion", (WIDTH_PX, height), |root| {
        let (top, rest) = root.split_vertically(TITLE_PX);
        let (first, rest) = rest.split_vertically(PANEL_PX);
        let (second, rest) = rest.split_vertically(PANEL_PX);
        let (third, legend_area) = rest.split_vertically(PANEL_PX + X_LABEL_PX);
        draw_title(&top, &title)?;
        let panel = Panel {
            time: time.clone(),
            boundaries: &boundaries,
        };
        panel.draw_joints(&first, &joints)?;
        panel.draw_pair(
            &second,
            "platform speed and yaw rate",
            [&speed, &yaw_rate],
            false,
        )?;
        panel.draw_pair(
            &third,
            "platform acceleration and yaw acceleration",
            [&acceleration, &yaw_acceleration],
            true,
        )?;
        legend::draw(&legend_area, &items)
    })?;
    let mut dashed: Vec<(usize, usize, RGBColor)> = traces
        .iter()
        .map(|t| (LIMIT_STYLE, t.quantity, t.colour))
        .collect();
    dashed.push((LIMIT_STYLE, LIMIT_SWATCH, style::LIMIT));
    Ok(style::apply_dashes(&svg, &dashed))
}

/// What every panel shares: the time axis and the segment boundaries on it.
struct Panel<'a> {
    time: Range<f64>,
    boundaries: &'a [f64],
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
    fn draw_joints(&self, area: &Area<'_>, joints: &[Trace<'_>]) -> Result<(), String> {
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
    fn draw_pair(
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

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn a_limit_is_written_with_at_most_four_significant_digits() {
        assert_eq!(significant(3.0), "3");
        assert_eq!(significant(1.2), "1.2");
        assert_eq!(significant(3.261166628968327), "3.261");
        assert_eq!(significant(1.9500000000000006), "1.95");
        assert_eq!(significant(0.000123456), "0.0001235");
        assert_eq!(significant(12345.6), "12346");
    }
}
