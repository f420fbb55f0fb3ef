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

/// Dashed reference lines (an exact solution) of a line chart.
pub(crate) const REFERENCE_GREY: RGBColor = RGBColor(120, 120, 120);

/// The caption font.
pub(crate) const CAPTION: (&str, u32) = ("sans-serif", 18);

/// Pixels around each chart.
pub(crate) const MARGIN: u32 = 12;

/// Dash and gap (pixels) of dashed lines.
pub(crate) const DASH: (u32, u32) = (6, 4);

/// The legend box: black border on translucent white.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .position(position)
        .draw()
}
