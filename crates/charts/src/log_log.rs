//! Log-log line charts (error against wall time or dt), with points flagged on the edges and
//! the legend in a panel of its own.
use crate::error::ChartError;
use crate::layout::{Layout, PixelBox};
use crate::legend::{draw_legend, hidden_under, legend_width, LegendEntry, Swatch};
use crate::look::{draw_line, draw_marker, Look};
use crate::marks::spread;
use crate::style::{captioned, palette, DASH, GREY, LABEL, MARGIN, NOTE_FONT};
use crate::ticks::LogLabels;
use plotters::prelude::*;
use std::path::Path;

/// One line of a [`LogLogChart`]: its points joined in the order given, each one marked.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLogSeries {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points, both > 0 and finite (others are skipped).
    pub points: Vec<(f64, f64)>,
    /// Its colour, marker and dash.
    pub look: Look,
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

/// The plot's size in pixels (inside the axes), about: the axes' width less the label areas.
const PLOT_PX: (f64, f64) = (
    820.0 - 2.0 * MARGIN as f64 - 72.0,
    604.0 - 2.0 * MARGIN as f64 - 48.0 - 30.0,
);

/// The legend entries: one line and marker per series (a series another covers says which:
/// within 2 px on both axes), then the floor.
fn entries(chart: &LogLogChart, x: (f64, f64), y: (f64, f64)) -> Vec<LegendEntry> {
    let curves: Vec<Vec<(f64, f64)>> = chart
        .series
        .iter()
        .map(|s| {
            let p = s.points.iter().filter(|p| positive(p));
            p.map(|p| (p.0.log10(), p.1.log10())).collect()
        })
        .collect();
    let tol = (
        2.0 * (x.1 / x.0).log10() / PLOT_PX.0,
        2.0 * (y.1 / y.0).log10() / PLOT_PX.1,
    );
    let hidden = hidden_under(&curves, tol);
    let series = chart
        .series
        .iter()
        .zip(hidden)
        .map(|(s, under)| LegendEntry {
            name: s.name.clone(),
            color: palette(s.look.color),
            swatch: Swatch::Method(s.look),
            note: under.map(|j| format!("hidden under {}", chart.series[j].name)),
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
    let legend = entries(chart, x, y);
    let column = legend_width(&legend).max(240);
    let root = SVGBackend::new(path, (820 + column, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(&x))?;
    let (upper, foot) = root.split_vertically(604);
    // The legend gets its own column on the right: it never hides a line.
    let (plot, side) = upper.split_horizontally(820);
    let below = captioned(&plot, &chart.title).map_err(|x| err(&x))?;
    let mut c = ChartBuilder::on(&below)
        .margin(MARGIN)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d((x.0..x.1).log_scale(), (y.0..y.1).log_scale())
        .map_err(|x| err(&x))?;
    // Labels 0.6 em per character plus a gap along x, one line plus a gap along y.
    let px = LABEL.1 as f64 / 1.24;
    let chars = format!("{:.0e}", x.0)
        .len()
        .max(format!("{:.0e}", x.1).len()) as f64;
    let x_labels = LogLabels::fit(x.0, x.1, PLOT_PX.0, 0.6 * px * chars + 10.0);
    let y_labels = LogLabels::fit(y.0, y.1, PLOT_PX.1, px + 6.0);
    c.configure_mesh()
        .x_desc(chart.x_desc.as_str())
        .y_desc(chart.y_desc.as_str())
        .label_style(LABEL)
        .axis_desc_style(LABEL)
        .x_label_formatter(&|v| x_labels.label(*v))
        .y_label_formatter(&|v| y_labels.label(*v))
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
    for s in &chart.series {
        let points: Vec<(i32, i32)> = s
            .points
            .iter()
            .filter(|p| positive(p))
            .map(|p| c.backend_coord(p))
            .collect();
        draw_line(&root, &s.look, &points, 2).map_err(|x| err(&x))?;
        for p in points {
            draw_marker(&root, &s.look, p, 4).map_err(|x| err(&x))?;
        }
    }
    draw_flags(&root, chart, &c.backend_coord(&(x.0, y.1 / 1.3)).1, &|v| {
        c.backend_coord(&(v, y.0 * 1.3))
    })
    .map_err(|x| err(&x))?;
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

/// The flagged points: crosses along the top edge (row `top`), triangles along the bottom
/// (`bottom(x)` is the pixel of `x` on it), spread so that none covers another.
fn draw_flags<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    chart: &LogLogChart,
    top: &i32,
    bottom: &dyn Fn(f64) -> (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (edge, step) in [(Edge::Top, 11), (Edge::Bottom, -11)] {
        let flags: Vec<&FlaggedPoint> = chart.flagged.iter().filter(|f| f.edge == edge).collect();
        let at: Vec<(i32, i32)> = flags
            .iter()
            .map(|f| {
                let (px, py) = bottom(f.x);
                (px, if edge == Edge::Top { *top } else { py })
            })
            .collect();
        for (f, p) in flags.iter().zip(spread(&at, 11, step)) {
            let look = chart.series.get(f.series).map_or(0, |s| s.look.color);
            let color = palette(look).stroke_width(2);
            match edge {
                Edge::Top => root.draw(&Cross::new(p, 5, color))?,
                Edge::Bottom => root.draw(&TriangleMarker::new(p, 5, color))?,
            }
        }
    }
    Ok(())
}
