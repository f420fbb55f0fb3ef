//! SVG plots of the regions (plotters, SVG backend).
use crate::region::{complex_region, oscillator_region, RegionGrid};
use crate::StabilityError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use timestep_integrators::Integrator;

/// The windows the regions are sampled and drawn on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotWindow {
    /// `Re z` range of the complex plane.
    pub re: (f64, f64),
    /// `Im z` range of the complex plane.
    pub im: (f64, f64),
    /// `w dt` range of the damped-oscillator plane.
    pub wdt: (f64, f64),
    /// `zeta` range of the damped-oscillator plane.
    pub zeta: (f64, f64),
    /// Grid points per axis (default 161).
    pub points: usize,
}

impl Default for PlotWindow {
    fn default() -> Self {
        Self {
            re: (-5.0, 3.0),
            im: (-4.0, 4.0),
            wdt: (0.0, 4.0),
            zeta: (0.0, 1.0),
            points: 161,
        }
    }
}

/// One method's sampled regions.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRegions {
    /// Method name.
    pub name: String,
    /// Region in the complex `z = lambda dt` plane (none for partitioned methods).
    pub complex: Option<RegionGrid>,
    /// Region in the damped-oscillator `(w dt, zeta)` plane.
    pub oscillator: RegionGrid,
}

impl MethodRegions {
    /// Sample both regions of `method` on `window`.
    pub fn compute(method: &dyn Integrator, window: &PlotWindow) -> Result<Self, StabilityError> {
        let n = window.points;
        Ok(Self {
            name: method.info().name.to_string(),
            complex: complex_region(method, window.re, window.im, n, n)?,
            oscillator: oscillator_region(method, window.wdt, window.zeta, n, n / 2 + 1)?,
        })
    }
}

/// Matplotlib's ten colours, then three more so that all thirteen methods of a chart
/// (ten fixed-step, three embedded pairs) differ.
pub(crate) const PALETTE: [RGBColor; 13] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(230, 171, 2),
    RGBColor(0, 109, 91),
];

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Horizontal runs of stable grid points as rectangles (compact SVG).
fn stable_runs(grid: &RegionGrid) -> Vec<[(f64, f64); 2]> {
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    let dx = (grid.xs[nx - 1] - grid.xs[0]) / (nx - 1) as f64;
    let dy = (grid.ys[ny - 1] - grid.ys[0]) / (ny - 1) as f64;
    let clamp_x = |x: f64| x.clamp(grid.xs[0], grid.xs[nx - 1]);
    let clamp_y = |y: f64| y.clamp(grid.ys[0], grid.ys[ny - 1]);
    let mut out = Vec::new();
    for j in 0..ny {
        let mut i = 0;
        while i < nx {
            if grid.at(i, j) <= 1.0 + crate::STABLE_TOL {
                let start = i;
                while i < nx && grid.at(i, j) <= 1.0 + crate::STABLE_TOL {
                    i += 1;
                }
                let (y0, y1) = (
                    clamp_y(grid.ys[j] - dy / 2.0),
                    clamp_y(grid.ys[j] + dy / 2.0),
                );
                let (x0, x1) = (
                    clamp_x(grid.xs[start] - dx / 2.0),
                    clamp_x(grid.xs[i - 1] + dx / 2.0),
                );
                out.push([(x0, y0), (x1, y1)]);
            } else {
                i += 1;
            }
        }
    }
    out
}

struct Layer<'a> {
    name: &'a str,
    grid: &'a RegionGrid,
    color: RGBColor,
    fill: bool,
}

#[allow(clippy::too_many_arguments)]
fn panel(
    area: &Area,
    title: &str,
    layers: &[Layer],
    x: (f64, f64),
    y: (f64, f64),
    x_desc: &str,
    y_desc: &str,
    legend: bool,
) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| e(&x))?;
    for layer in layers.iter().filter(|l| l.fill) {
        let style = layer.color.mix(0.3).filled();
        chart
            .draw_series(
                stable_runs(layer.grid)
                    .into_iter()
                    .map(|r| Rectangle::new(r, style)),
            )
            .map_err(|x| e(&x))?;
    }
    let grey = RGBColor(160, 160, 160);
    if x.0 < 0.0 && x.1 > 0.0 {
        chart
            .draw_series(LineSeries::new([(0.0, y.0), (0.0, y.1)], grey))
            .map_err(|x| e(&x))?;
    }
    if y.0 < 0.0 && y.1 > 0.0 {
        chart
            .draw_series(LineSeries::new([(x.0, 0.0), (x.1, 0.0)], grey))
            .map_err(|x| e(&x))?;
    }
    for layer in layers {
        let style = layer.color.stroke_width(2);
        let mut labelled = false;
        for line in layer.grid.boundary() {
            let anno = chart
                .draw_series(LineSeries::new(line, style))
                .map_err(|x| e(&x))?;
            if legend && !labelled {
                let c = layer.color;
                anno.label(layer.name)
                    .legend(move |(px, py)| PathElement::new(vec![(px, py), (px + 18, py)], c));
                labelled = true;
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

pub(crate) fn plot_error(path: &Path, reason: String) -> StabilityError {
    StabilityError::Plot {
        path: path.display().to_string(),
        reason,
    }
}

/// Write one method's regions to an SVG: the complex plane (if it has one) beside the
/// damped-oscillator plane, stable points shaded and the boundary `|amplification| = 1` drawn.
pub fn plot_method(
    path: &Path,
    regions: &MethodRegions,
    window: &PlotWindow,
) -> Result<(), StabilityError> {
    let color = PALETTE[0];
    let root = SVGBackend::new(path, (1000, 460)).into_drawing_area();
    root.fill(&WHITE)
        .map_err(|x| plot_error(path, x.to_string()))?;
    let (left, right) = root.split_horizontally(500);
    if let Some(grid) = &regions.complex {
        let layer = Layer {
            name: &regions.name,
            grid,
            color,
            fill: true,
        };
        panel(
            &left,
            &format!("{}: |R(z)| <= 1, z = lambda dt", regions.name),
            &[layer],
            window.re,
            window.im,
            "Re z",
            "Im z",
            false,
        )
        .map_err(|r| plot_error(path, r))?;
    } else {
        left.draw(&Text::new(
            format!("{}: partitioned, no first-order form", regions.name),
            (40, 220),
            ("sans-serif", 18),
        ))
        .map_err(|x| plot_error(path, x.to_string()))?;
    }
    let layer = Layer {
        name: &regions.name,
        grid: &regions.oscillator,
        color,
        fill: true,
    };
    panel(
        &right,
        &format!("{}: damped oscillator, rho <= 1", regions.name),
        &[layer],
        window.wdt,
        window.zeta,
        "w dt",
        "zeta",
        false,
    )
    .map_err(|r| plot_error(path, r))?;
    root.present().map_err(|x| plot_error(path, x.to_string()))
}

/// Write the boundaries of several methods' regions over each other to one SVG.
pub fn plot_overlay(
    path: &Path,
    methods: &[MethodRegions],
    window: &PlotWindow,
) -> Result<(), StabilityError> {
    let root = SVGBackend::new(path, (1200, 560)).into_drawing_area();
    root.fill(&WHITE)
        .map_err(|x| plot_error(path, x.to_string()))?;
    let (left, right) = root.split_horizontally(600);
    let complex: Vec<Layer> = methods
        .iter()
        .enumerate()
        .filter_map(|(k, m)| {
            m.complex.as_ref().map(|grid| Layer {
                name: &m.name,
                grid,
                color: PALETTE[k % PALETTE.len()],
                fill: false,
            })
        })
        .collect();
    panel(
        &left,
        "stability boundaries, z = lambda dt",
        &complex,
        window.re,
        window.im,
        "Re z",
        "Im z",
        true,
    )
    .map_err(|r| plot_error(path, r))?;
    let osc: Vec<Layer> = methods
        .iter()
        .enumerate()
        .map(|(k, m)| Layer {
            name: &m.name,
            grid: &m.oscillator,
            color: PALETTE[k % PALETTE.len()],
            fill: false,
        })
        .collect();
    panel(
        &right,
        "damped oscillator boundaries",
        &osc,
        window.wdt,
        window.zeta,
        "w dt",
        "zeta",
        true,
    )
    .map_err(|r| plot_error(path, r))?;
    root.present().map_err(|x| plot_error(path, x.to_string()))
}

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
pub fn plot_log_log(path: &Path, chart: &LogLogChart) -> Result<(), StabilityError> {
    let err = |x: &dyn std::fmt::Display| plot_error(path, x.to_string());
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
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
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
    let grey = RGBColor(160, 160, 160);
    if let Some((level, _)) = &chart.floor {
        c.draw_series(DashedLineSeries::new(
            [(x.0, *level), (x.1, *level)],
            6,
            4,
            grey.stroke_width(1),
        ))
        .map_err(|x| err(&x))?;
    }
    for (k, s) in chart.series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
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
        let color = PALETTE[f.series % PALETTE.len()].stroke_width(2);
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
    let font = ("sans-serif", 13);
    let mut row = 48;
    for (k, s) in chart.series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        legend
            .draw(&PathElement::new(
                vec![(4, row), (26, row)],
                color.stroke_width(2),
            ))
            .map_err(|x| err(&x))?;
        legend
            .draw(&Circle::new((15, row), 3, color.filled()))
            .map_err(|x| err(&x))?;
        legend
            .draw(&Text::new(s.name.clone(), (32, row - 7), font))
            .map_err(|x| err(&x))?;
        row += 20;
    }
    if let Some((_, label)) = &chart.floor {
        row += 6;
        legend
            .draw(&PathElement::new(vec![(4, row), (26, row)], grey))
            .map_err(|x| err(&x))?;
        legend
            .draw(&Text::new(label.clone(), (32, row - 7), font))
            .map_err(|x| err(&x))?;
    }
    foot.draw(&Text::new(chart.note.clone(), (76, 4), ("sans-serif", 14)))
        .map_err(|x| err(&x))?;
    root.present().map_err(|x| err(&x))
}

#[cfg(test)]
mod tests {
    use super::PALETTE;

    #[test]
    fn every_method_of_a_chart_gets_its_own_colour() {
        let methods =
            timestep_integrators::registry().len() + timestep_integrators::pair_names().len();
        assert!(methods <= PALETTE.len(), "{methods} methods");
        for (i, a) in PALETTE.iter().enumerate() {
            for b in &PALETTE[..i] {
                assert_ne!((a.0, a.1, a.2), (b.0, b.1, b.2));
            }
        }
    }
}
