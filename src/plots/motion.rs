//! Motion against time, to check a plan against the robot's data sheet: three panels on one
//! time axis — the joint rates q̇_i [rad/s] with each joint's stated velocity limit at ±, the
//! platform speed |(ẋ, ẏ)| [m/s] and yaw rate |θ̇| [rad/s], and the platform acceleration
//! |(ẍ, ÿ)| [m/s²] and yaw acceleration |θ̈| [rad/s²], each with its stated limit. A limit is
//! a dashed line in its curve's colour, drawn only where the robot document states it; the
//! legend gives every limit's value or says that none is stated. Light grey vertical lines
//! mark the boundaries between segments.

use super::legend::{self, Item, Swatch};
use super::motion_curves::MotionCurves;
use super::motion_panels::{LIMIT_STYLE, Panel, Trace, X_LABEL_PX};
use super::{PlotError, draw_title, render_svg, style};
use crate::job::PlannerKind;
use crate::planning::Plan;
use crate::robot::{MotionLimits, N_JOINTS};
use plotters::prelude::*;

const WIDTH_PX: u32 = 960;
const TITLE_PX: u32 = 40;
/// Height of one panel without the time axis' labels [px].
const PANEL_PX: u32 = 230;
/// The marker quantity of the legend's "stated limit" swatch; curves use 0..10.
const LIMIT_SWATCH: usize = 10;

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
        .map(|i| {
            Trace::new(
                format!("joint {}", i + 1),
                "rad/s",
                style::JOINTS[i],
                i,
                &curves.joint_rate[i],
                limits.joint_velocity_rad_s[i],
            )
        })
        .collect();
    let (translation, rotation) = (style::TRANSLATION, style::ROTATION);
    let speed = Trace::new(
        "platform speed",
        "m/s",
        translation,
        6,
        &curves.speed,
        limits.platform_speed_m_s,
    );
    let yaw_rate = Trace::new(
        "yaw rate",
        "rad/s",
        rotation,
        7,
        &curves.yaw_rate,
        limits.platform_yaw_rate_rad_s,
    );
    let acceleration = Trace::new(
        "platform acceleration",
        "m/s²",
        translation,
        8,
        &curves.acceleration,
        limits.platform_acceleration_m_s2,
    );
    let yaw_acceleration = Trace::new(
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
    let mut items: Vec<Item> = traces.iter().map(|t| legend_item(t)).collect();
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

/// The legend entry of `trace`: its stated limit, or that none is stated.
fn legend_item(trace: &Trace<'_>) -> Item {
    let text = if trace.limit.is_finite() {
        let sign = if trace.quantity < N_JOINTS {
            "±"
        } else {
            "≤ "
        };
        format!(
            "{}: {sign}{} {}",
            trace.label,
            significant(trace.limit),
            trace.unit
        )
    } else {
        format!("{}: no limit stated", trace.label)
    };
    Item::new(Swatch::Line(trace.colour, 2), text)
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
