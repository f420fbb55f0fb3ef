//! Log-log line charts (error against wall time or dt), with points flagged on the edges and
//! the legend in a panel of its own.
use crate::error::ChartError;
use crate::style::{palette, CAPTION, DASH, GREY, MARGIN};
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

/// Write `chart` as an SVG, log scale on both axes, to `path`.
pub fn plot_log_log(path: &Path, chart: &LogLogChart) -> Result<(), ChartError> {
    let err = |x: &dyn std::fmt::Display| ChartError::new(path, x);
    let positive = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0;
    let xs = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter(|p| positive(p)).map(|p| p.0))
        .chain(chart.flagged.iter().map(|f| f.x));
    let x = log_range(xs, 1.5);
    let ys = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().filter(|p| positive(p)).map(|p| p.1))
        .chain(chart.floor.iter().map(|f| f.0));
    let y = log_range(ys, 3.0);
    let root = SVGBackend::new(path, (1060, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(&x))?;
    let (upper, foot) = root.split_vertically(610);
    // The legend gets its own panel on the right: it never hides a line.
    let (plot, legend) = upper.split_horizontally(820);
    let mut c = ChartBuilder::on(&plot)
        .caption(&chart.title, CAPTION)
        .margin(MARGIN)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())
        .map_err(|x| err(&x))?;
    c.configure_mesh()
        .x_desc(chart.x_desc.as_str())
        .y_desc(chart.y_desc.as_str())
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
    draw_legend(&legend, chart).map_err(|x| err(&x))?;
    foot.draw(&Text::new(chart.note.clone(), (76, 4), ("sans-serif", 14)))
        .map_err(|x| err(&x))?;
    root.present().map_err(|x| err(&x))
}

/// The legend panel of a log-log chart: one line and marker per series, then the floor.
fn draw_legend<DB: DrawingBackend>(
    legend: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &LogLogChart,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 13);
    let mut row = 48;
    for (k, s) in chart.series.iter().enumerate() {
        let color = palette(k);
        legend.draw(&PathElement::new(
            vec![(4, row), (26, row)],
            color.stroke_width(2),
        ))?;
        legend.draw(&Circle::new((15, row), 3, color.filled()))?;
        legend.draw(&Text::new(s.name.clone(), (32, row - 7), font))?;
        row += 20;
    }
    if let Some((_, label)) = &chart.floor {
        row += 6;
        legend.draw(&PathElement::new(vec![(4, row), (26, row)], GREY))?;
        legend.draw(&Text::new(label.clone(), (32, row - 7), font))?;
    }
    Ok(())
}
