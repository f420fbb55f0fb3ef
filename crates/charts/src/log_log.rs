//! Log-log line charts (error against wall time or dt), with points flagged on the edges and
//! the legend in a panel of its own.
use crate::error::ChartError;
use crate::layout::{Layout, PixelBox};
use crate::legend::{draw_legend, legend_width, LegendEntry, Swatch};
use crate::style::{palette, CAPTION, DASH, GREY, LABEL, MARGIN, NOTE_FONT};
use plotters::prelude::*;
use std::path::Path;

/// One line of a [`LogLogChart`]: its points joined in the order given, each one marked.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLogSeries {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points, both > 0 and finite (others are skipped).
    pub points: Vec<(f64, f64)>,
}

/// Which edge of the plot a [`FlaggedPoint`] sits on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// The top edge, drawn as a cross.
    Top,
    /// The bottom edge, drawn as a triangle.
    Bottom,
}

/// A point that has an x but no y worth plotting (a diverged run, an error the reference does
/// not resolve): drawn apart from the lines, on an edge, in its series' colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlaggedPoint {
    /// Index of its series in [`LogLogChart::series`] (for the colour).
    pub series: usize,
    /// Its x (> 0).
    pub x: f64,
    /// Where it is drawn.
    pub edge: Edge,
}

/// A log-log line chart in the style of the region plots (same palette, fonts and legend).
#[derive(Debug, Clone, PartialEq)]
pub struct LogLogChart {
    /// Caption.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_desc: String,
    /// y-axis label, with its unit.
    pub y_desc: String,
    /// One line per series.
    pub series: Vec<LogLogSeries>,
    /// Points drawn apart on the edges.
    pub flagged: Vec<FlaggedPoint>,
    /// A horizontal dashed line, e.g. the smallest error a reference resolves, and its label.
    pub floor: Option<(f64, String)>,
    /// A line of text under the chart saying what the edge markers mean.
    pub note: String,
}

/// `[lo / pad, hi * pad]` around the finite positive values, or `[1e-3, 1]` with none.
fn log_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if hi == 0.0 {
        (1e-3, 1.0)
    } else {
        (lo / pad, hi * pad)
    }
}

/// The legend entries: one line and marker per series, then the floor.
fn entries(chart: &LogLogChart) -> Vec<LegendEntry> {
    let series = chart.series.iter().enumerate().map(|(k, s)| LegendEntry {
        name: s.name.clone(),
        color: palette(k),
        swatch: Swatch::LineAndDot,
        note: None,
    });
    let floor = chart.floor.iter().map(|(_, label)| LegendEntry {
        name: label.clone(),
        color: GREY,
        swatch: Swatch::Dashed,
        note: None,
    });
    series.chain(floor).collect()
}

/// Write `chart` as an SVG, log scale on both axes, to `path`.
pub fn plot_log_log(path: &Path, chart: &LogLogChart) -> Result<(), ChartError> {
    let layout = draw(path, chart).map_err(|x| ChartError::new(path, x))?;
    layout.record(path)
}

/// A finite positive point (the others are not drawn on log axes).
fn positive(&(x, y): &(f64, f64)) -> bool {
    x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0
}

/// The x and y windows: the positive points, flags and floor, padded.
fn windows(chart: &LogLogChart) -> ((f64, f64), (f64, f64)) {
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter(|p| positive(p)).map(|p| p.0))
        .chain(chart.flagged.iter().map(|f| f.x));
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter(|p| positive(p)).map(|p| p.1))
        .chain(chart.floor.iter().map(|f| f.0));
    (log_range(xs, 1.5), log_range(ys, 3.0))
}

/// Draw `chart` into the SVG at `path`; returns where its plot and legend went.
fn draw(path: &Path, chart: &LogLogChart) -> Result<Layout, String> {
    let err = |x: &dyn std::fmt::Display| x.to_string();
    let (x, y) = windows(chart);
    let legend = entries(chart);
    let column = legend_width(&legend).max(240);
    let root = SVGBackend::new(path, (820 + column, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(&x))?;
    let (upper, foot) = root.split_vertically(604);
    // The legend gets its own column on the right: it never hides a line.
    let (plot, side) = upper.split_horizontally(820);
    let mut c = ChartBuilder::on(&plot)
        .caption(&chart.title, CAPTION)
        .margin(MARGIN)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())
        .map_err(|x| err(&x))?;
    c.configure_mesh()
        .x_desc(chart.x_desc.as_str())
        .y_desc(chart.y_desc.as_str())
        .label_style(LABEL)
        .axis_desc_style(LABEL)
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| err(&x))?;
    if let Some((level, _)) = &chart.floor {
        c.draw_series(DashedLineSeries::new(
            [(x.0, *level), (x.1, *level)],
            DASH.0,
            DASH.1,
            GREY.stroke_width(1),
        ))
        .map_err(|x| err(&x))?;
    }
    for (k, s) in chart.series.iter().enumerate() {
        let color = palette(k);
        let points: Vec<(f64, f64)> = s.points.iter().copied().filter(positive).collect();
        c.draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
            .map_err(|x| err(&x))?;
        c.draw_series(
            points
                .into_iter()
                .map(|p| Circle::new(p, 3, color.filled())),
        )
        .map_err(|x| err(&x))?;
    }
    for f in &chart.flagged {
        let color = palette(f.series).stroke_width(2);
        match f.edge {
            Edge::Top => c
                .draw_series([Cross::new((f.x, y.1 / 1.3), 5, color)])
                .map(|_| ()),
            Edge::Bottom => c
                .draw_series([TriangleMarker::new((f.x, y.0 * 1.3), 5, color)])
                .map(|_| ()),
        }
        .map_err(|x| err(&x))?;
    }
    let area = PixelBox::of_area(c.plotting_area());
    let legend = draw_legend(&side, &legend, area.y0).map_err(|x| err(&x))?;
    foot.draw(&Text::new(
        chart.note.clone(),
        (76, 4),
        ("sans-serif", NOTE_FONT),
    ))
    .map_err(|x| err(&x))?;
    root.present().map_err(|x| err(&x))?;
    Ok(Layout {
        plots: vec![area],
        legend,
    })
}
