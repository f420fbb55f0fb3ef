//! The one style of every chart: palette, fonts, margins, mesh and legend box.
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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

/// Pixels between a caption's last line and the plot (the top tick label reaches into it).
const CAPTION_GAP: i32 = 14;

/// The lines of caption `title` in an area `width` pixels wide: one line when it fits (0.6 em
/// per character), else split after its first `": "`.
fn caption_lines(title: &str, width: i32) -> Vec<&str> {
    let px = CAPTION.1 as f64 / 1.24;
    let fits = 0.6 * px * title.chars().count() as f64 <= (width - 2 * MARGIN as i32) as f64;
    match title.split_once(": ") {
        Some((head, tail)) if !fits => vec![head, tail],
        _ => vec![title],
    }
}

/// Draw `title` centred at the top of `area` (on two lines when it is too wide) and return
/// the area below it, a gap left so that no tick label reaches the caption.
pub(crate) fn captioned<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    let lines = caption_lines(title, w as i32);
    let row = (CAPTION.1 as f64 / 1.24 * 1.25).ceil() as i32;
    let style = TextStyle::from(CAPTION.into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    for (k, line) in lines.iter().enumerate() {
        let y = MARGIN as i32 + k as i32 * row;
        area.draw(&Text::new(
            line.to_string(),
            (w as i32 / 2, y),
            style.clone(),
        ))?;
    }
    let band = MARGIN as i32 + lines.len() as i32 * row + CAPTION_GAP - MARGIN as i32;
    Ok(area.split_vertically(band.max(0) as u32).1)
}
