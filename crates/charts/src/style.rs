//! The one style of every chart: palette, fonts, margins, mesh and legend box.
use plotters::prelude::*;

/// Matplotlib's ten colours, then three more so that all thirteen methods of a chart
/// (ten fixed-step, three embedded pairs) differ; as `(red, green, blue)`.
pub const PALETTE: [(u8, u8, u8); 15] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (0, 0, 0),
    (230, 171, 2),
    (0, 109, 91),
    (153, 51, 102),
    (86, 180, 233),
];

/// Colour `index` of the palette (it wraps around).
pub(crate) fn palette(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Axis lines through zero, reference-floor lines and their legend entry.
pub(crate) const GREY: RGBColor = RGBColor(160, 160, 160);

/// Dashed reference lines (an exact solution) of a line chart: a dark grey that is no colour
/// of the palette (far from its grey and its black).
pub const REFERENCE: (u8, u8, u8) = (50, 50, 50);

/// [`REFERENCE`] as a plotters colour.
pub(crate) const REFERENCE_COLOR: RGBColor = RGBColor(REFERENCE.0, REFERENCE.1, REFERENCE.2);

// Font sizes are plotters' sizes: its SVG backend writes `font-size` = size / 1.24.

/// The caption font (16.1 px in the SVG).
pub(crate) const CAPTION: (&str, u32) = ("sans-serif", 20);

/// Tick labels and axis descriptions: 14.5 px in the SVG, so at least 11 px on the report's
/// 1100 px wide page for charts up to 1450 px wide.
pub(crate) const LABEL: (&str, u32) = ("sans-serif", 18);

/// Legend entries (14.5 px in the SVG).
pub(crate) const LEGEND_FONT: u32 = 18;

/// The grey second line of a legend entry, and notes under a chart (14.5 px in the SVG).
pub(crate) const NOTE_FONT: u32 = 18;

/// Pixels around each chart.
pub(crate) const MARGIN: u32 = 12;

/// Dash and gap (pixels) of dashed lines.
pub(crate) const DASH: (u32, u32) = (10, 6);
