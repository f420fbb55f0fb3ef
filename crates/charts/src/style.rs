//! The one style of every chart: palette, fonts, margins, mesh and legend box.
use plotters::prelude::*;

/// Kelly's colours of maximum contrast (K. L. Kelly, "Twenty-two colors of maximum contrast",
/// Color Engineering 3, 1965) without white, black, olive green and yellowish brown (too near
/// the page and the [`REFERENCE`] grey); as `(red, green, blue)`. Ordered so that the methods
/// of one family (one marker) get colours far apart (CIEDE2000 >= 30, tested over the
/// registry); the last three are spares for new method variants.
pub const PALETTE: [(u8, u8, u8); 18] = [
    (135, 86, 146),  // #875692 purple
    (132, 132, 130), // #848482 gray
    (136, 45, 23),   // #882D17 reddish-brown
    (249, 147, 121), // #F99379 yellowish-pink
    (243, 195, 0),   // #F3C300 yellow
    (190, 0, 50),    // #BE0032 red
    (243, 132, 0),   // #F38400 orange
    (230, 143, 172), // #E68FAC purplish-pink
    (141, 182, 0),   // #8DB600 yellow-green
    (96, 78, 151),   // #604E97 violet
    (0, 136, 86),    // #008856 green
    (226, 88, 34),   // #E25822 reddish-orange
    (246, 166, 0),   // #F6A600 orange-yellow
    (0, 103, 165),   // #0067A5 blue
    (179, 68, 108),  // #B3446C purplish-red
    (161, 202, 241), // #A1CAF1 light-blue
    (194, 178, 128), // #C2B280 buff
    (220, 211, 0),   // #DCD300 greenish-yellow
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
