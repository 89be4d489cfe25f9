//! Colours, fonts and line dashes shared by the plots.
//!
//! plotters' shape styles have no dash pattern, so a dashed line is drawn in a reserved
//! *marker colour* `#01KKQQ` (no other element of these plots uses red channel 1) and
//! [`apply_dashes`] rewrites that stroke into the real colour plus `stroke-dasharray`.

use crate::trajectory::SegmentKind;
use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Map any displayable drawing error to the `String` that `render_svg` wraps.
pub(crate) fn msg<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

pub const FONT_FAMILY: &str = "sans-serif";

/// Thesis Figure 5.4: centre path green, wheel paths blue.
pub const CENTRE_PATH: RGBColor = RGBColor(0, 150, 40);
pub const WHEEL_PATH: RGBColor = RGBColor(30, 80, 220);
pub const FOOTPRINT: RGBColor = RGBColor(40, 40, 40);
pub const START: RGBColor = RGBColor(150, 150, 150);
pub const ARM_BASE: RGBColor = RGBColor(230, 120, 0);
pub const WALL: RGBColor = RGBColor(110, 110, 110);
pub const OBSTACLE: RGBColor = RGBColor(140, 90, 50);
pub const TASK: RGBColor = RGBColor(200, 20, 60);

/// Energy curves: one colour per quantity.
pub const TOTAL: RGBColor = RGBColor(20, 20, 20);
pub const ARM: RGBColor = RGBColor(200, 40, 40);
pub const PLATFORM: RGBColor = RGBColor(30, 80, 220);

/// Convergence: feasible best cost, and penalized iterations (Figure 5.3's red).
pub const FEASIBLE: RGBColor = RGBColor(20, 40, 120);
pub const PENALIZED: RGBColor = RGBColor(220, 20, 20);

/// Motion: one colour per joint, and the platform's translation and rotation.
pub const JOINTS: [RGBColor; 6] = [
    RGBColor(200, 40, 40),
    RGBColor(0, 150, 40),
    RGBColor(150, 50, 180),
    RGBColor(0, 150, 160),
    RGBColor(130, 90, 30),
    RGBColor(220, 60, 160),
];
pub const TRANSLATION: RGBColor = RGBColor(30, 80, 220);
pub const ROTATION: RGBColor = RGBColor(230, 120, 0);
/// A stated limit without a quantity of its own (the legend's swatch), and the light lines
/// that mark segment boundaries.
pub const LIMIT: RGBColor = RGBColor(90, 90, 90);
pub const BOUNDARY: RGBColor = RGBColor(205, 205, 205);

/// The colour of a segment kind in the stage-2 convergence plot.
pub fn kind_colour(kind: SegmentKind) -> RGBColor {
    match kind {
        SegmentKind::PlatformMove => RGBColor(0, 150, 40),
        SegmentKind::ArmToTask => RGBColor(30, 80, 220),
        SegmentKind::TaskIn => RGBColor(230, 120, 0),
        SegmentKind::TaskOut => RGBColor(150, 50, 180),
        SegmentKind::ArmToRest => RGBColor(200, 40, 40),
    }
}

/// A readable name of a segment kind.
pub fn kind_name(kind: SegmentKind) -> &'static str {
    match kind {
        SegmentKind::PlatformMove => "platform move",
        SegmentKind::ArmToTask => "arm to task",
        SegmentKind::TaskIn => "task in",
        SegmentKind::TaskOut => "task out",
        SegmentKind::ArmToRest => "arm to rest",
    }
}

/// All kinds in plan order.
pub const KINDS: [SegmentKind; 5] = [
    SegmentKind::PlatformMove,
    SegmentKind::ArmToTask,
    SegmentKind::TaskIn,
    SegmentKind::TaskOut,
    SegmentKind::ArmToRest,
];

pub fn font(size_px: u32) -> TextStyle<'static> {
    (FONT_FAMILY, size_px).into_font().color(&BLACK)
}

pub fn centred() -> Pos {
    Pos::new(HPos::Center, VPos::Center)
}

pub fn centred_top() -> Pos {
    Pos::new(HPos::Center, VPos::Top)
}

pub fn left_centre() -> Pos {
    Pos::new(HPos::Left, VPos::Center)
}

/// Line styles of the plans in a multi-plan chart; they repeat after four plans.
pub const DASHES: [Option<&str>; 4] = [None, Some("9 5"), Some("2 4"), Some("12 4 2 4")];

/// The dash pattern of plan `index`.
pub fn dash_of(index: usize) -> Option<&'static str> {
    DASHES[index % DASHES.len()]
}

/// The colour to draw a line of quantity `quantity` (< 256) of plan `index` in: the real
/// colour for solid lines, a marker colour that [`apply_dashes`] replaces for dashed ones.
pub fn stroke_colour(real: RGBColor, index: usize, quantity: usize) -> RGBColor {
    match dash_of(index) {
        None => real,
        Some(_) => RGBColor(1, (index % DASHES.len()) as u8, quantity as u8),
    }
}

/// Replace every marker stroke of `(index, quantity, real colour)` by the real colour and
/// its dash pattern.
pub fn apply_dashes(svg: &str, lines: &[(usize, usize, RGBColor)]) -> String {
    let mut out = svg.to_string();
    for &(index, quantity, real) in lines {
        let Some(dash) = dash_of(index) else { continue };
        let marker = hex(stroke_colour(real, index, quantity));
        out = out.replace(
            &format!("stroke=\"{marker}\""),
            &format!("stroke=\"{}\" stroke-dasharray=\"{dash}\"", hex(real)),
        );
        out = out.replace(
            &format!("fill=\"{marker}\""),
            &format!("fill=\"{}\"", hex(real)),
        );
    }
    out
}

/// `#RRGGBB`, as plotters' SVG backend writes colours.
pub fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Draw a chart's mesh in the plots' common style: light grey grid with at most 4 light lines
/// per step, tick labels of `label_px` and axis descriptions 2 px larger. `mesh` carries the
/// plot's own descriptions and formatters.
pub fn draw_mesh<X, Y, XT, YT, DB>(
    mesh: &mut MeshStyle<'_, '_, X, Y, DB>,
    label_px: u32,
) -> Result<(), String>
where
    X: Ranged<ValueType = XT> + ValueFormatter<XT>,
    Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
    DB: DrawingBackend,
{
    mesh.light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(4)
        .label_style(font(label_px))
        .axis_desc_style(font(label_px + 2))
        .draw()
        .map_err(msg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dashed_marker_stroke_becomes_the_real_colour_with_its_dash_pattern() {
        let marker = hex(stroke_colour(ARM, 1, 2));
        assert_eq!(marker, "#010102");
        let svg = format!("<polyline stroke=\"{marker}\" points=\"0,0 1,1\"/>");
        let out = apply_dashes(&svg, &[(1, 2, ARM)]);
        assert_eq!(
            out,
            "<polyline stroke=\"#C82828\" stroke-dasharray=\"9 5\" points=\"0,0 1,1\"/>"
        );
    }

    #[test]
    fn the_first_plan_is_solid_and_keeps_its_colour() {
        assert_eq!(stroke_colour(TOTAL, 0, 0), TOTAL);
        assert_eq!(stroke_colour(TOTAL, 4, 0), TOTAL);
        let svg = "<polyline stroke=\"#141414\"/>";
        assert_eq!(apply_dashes(svg, &[(0, 0, TOTAL)]), svg);
    }

    #[test]
    fn no_plot_colour_uses_the_marker_red_channel() {
        let mut colours = vec![
            CENTRE_PATH,
            WHEEL_PATH,
            FOOTPRINT,
            START,
            ARM_BASE,
            WALL,
            OBSTACLE,
            TASK,
            TOTAL,
            ARM,
            PLATFORM,
            FEASIBLE,
            PENALIZED,
            TRANSLATION,
            ROTATION,
            LIMIT,
            BOUNDARY,
            BLACK,
            WHITE,
        ];
        colours.extend(KINDS.map(kind_colour));
        colours.extend(JOINTS);
        assert!(colours.iter().all(|c| c.0 != 1));
    }
}
