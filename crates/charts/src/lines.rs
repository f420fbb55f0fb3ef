//! Line charts on linear axes (energy against time, phase portraits), the legend in a column
//! to the right of the plot.
use crate::error::ChartError;
use crate::layout::{Layout, PixelBox};
use crate::legend::{draw_legend, hidden_under_by, legend_width, LegendEntry, Swatch};
use crate::look::{draw_line, draw_marker, Look};
use crate::marks::spread;
use crate::style::{captioned, palette, DASH, LABEL, MARGIN, REFERENCE_COLOR};
use crate::ticks::tick_label;
use plotters::prelude::*;
use std::path::Path;

/// One line of a [`LineChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChartLine {
    /// Legend entry.
    pub name: String,
    /// Its colour, marker and dash (the same method keeps the same look across charts).
    pub look: Look,
    /// Points joined in order; non-finite points and points outside the window break the line.
    pub points: Vec<(f64, f64)>,
    /// Dashed in the reference colour ([`crate::REFERENCE`]), for references such as an
    /// exact solution.
    pub reference: bool,
    /// A cross drawn at this point with the line's colour (e.g. where a run diverged).
    pub mark: Option<(f64, f64)>,
}

/// A line chart on linear axes.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Caption.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_desc: String,
    /// y-axis label, with its unit.
    pub y_desc: String,
    /// The lines.
    pub lines: Vec<ChartLine>,
    /// x window (default: the data's range).
    pub x_range: Option<(f64, f64)>,
    /// y window (default: the data's range, padded 5%).
    pub y_range: Option<(f64, f64)>,
    /// Size in pixels.
    pub size: (u32, u32),
}

fn data_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad * span, hi + pad * span)
}

/// The runs of consecutive points inside the window (a point outside ends a run).
fn segments(points: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |&(a, b): &(f64, f64)| {
        a.is_finite() && b.is_finite() && a >= x.0 && a <= x.1 && b >= y.0 && b <= y.1
    };
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for p in points {
        if inside(p) {
            out.last_mut().expect("one run").push(*p);
        } else if !out.last().expect("one run").is_empty() {
            out.push(Vec::new());
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// The legend entries: one per line; a line that a later line covers says which one hides it.
/// Covered: the same number of drawn points (those inside the window), each within 2 px of
/// the later line's segments next to the same point, on a plot `px` pixels large. Two runs
/// that leave the window at the same step (both diverged) hide one another as drawn, whatever
/// they do outside it.
fn entries(chart: &LineChart, x: (f64, f64), y: (f64, f64), px: (f64, f64)) -> Vec<LegendEntry> {
    let to_px = |&(a, b): &(f64, f64)| {
        (
            (a - x.0) / (x.1 - x.0) * px.0,
            (b - y.0) / (y.1 - y.0) * px.1,
        )
    };
    let curves: Vec<Vec<(f64, f64)>> = chart
        .lines
        .iter()
        .map(|l| {
            segments(&l.points, x, y)
                .concat()
                .iter()
                .map(to_px)
                .collect()
        })
        .collect();
    let hidden = hidden_under_by(&curves, |a, b| covered(a, b, 2.0));
    chart
        .lines
        .iter()
        .zip(hidden)
        .map(|(line, under)| LegendEntry {
            name: line.name.clone(),
            color: line_color(line),
            swatch: if line.reference {
                Swatch::Dashed
            } else {
                Swatch::Method(line.look)
            },
            note: under.map(|j| format!("hidden under {}", chart.lines[j].name)),
        })
        .collect()
}

/// Every point of `a` lies within `tol` of `b`'s segment before or after the same index
/// (`a` and `b` of one length, not empty).
fn covered(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> bool {
    let near = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
        let (dx, dy) = (r.0 - q.0, r.1 - q.1);
        let len2 = dx * dx + dy * dy;
        let s = if len2 > 0.0 {
            (((p.0 - q.0) * dx + (p.1 - q.1) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - q.0 - s * dx).hypot(p.1 - q.1 - s * dy) <= tol
    };
    !a.is_empty()
        && a.len() == b.len()
        && a.iter().enumerate().all(|(k, &p)| {
            near(p, b[k.saturating_sub(1)], b[k]) || near(p, b[k], b[(k + 1).min(b.len() - 1)])
        })
}

fn line_color(line: &ChartLine) -> RGBColor {
    if line.reference {
        REFERENCE_COLOR
    } else {
        palette(line.look.color)
    }
}

/// Write `chart` as an SVG to `path`.
pub fn plot_lines(path: &Path, chart: &LineChart) -> Result<(), ChartError> {
    let layout = draw(path, chart).map_err(|x| ChartError::new(path, x))?;
    layout.record(path)
}

/// Draw `chart` into the SVG at `path`; returns where its plot and legend went.
fn draw(path: &Path, chart: &LineChart) -> Result<Layout, String> {
    let err = |x: &dyn std::fmt::Display| x.to_string();
    let all = || chart.lines.iter().flat_map(|l| l.points.iter());
    let x = chart
        .x_range
        .unwrap_or_else(|| data_range(all().map(|p| p.0), 0.0));
    let y = chart
        .y_range
        .unwrap_or_else(|| data_range(all().map(|p| p.1), 0.05));
    let no_notes = entries(chart, x, y, (f64::INFINITY, f64::INFINITY));
    let px = (
        chart.size.0 as f64 - legend_width(&no_notes) as f64 - 76.0 - 2.0 * MARGIN as f64,
        chart.size.1 as f64 - 48.0 - 2.0 * MARGIN as f64 - 30.0,
    );
    let legend = entries(chart, x, y, px);
    let root = SVGBackend::new(path, chart.size).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(&x))?;
    let (plot, column) =
        root.split_horizontally(chart.size.0.saturating_sub(legend_width(&legend)));
    let below = captioned(&plot, &chart.title).map_err(|x| err(&x))?;
    let mut c = ChartBuilder::on(&below)
        .margin(MARGIN)
        .x_label_area_size(48)
        .y_label_area_size(76)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|x| err(&x))?;
    let (xs, ys) = (x.1 - x.0, y.1 - y.0);
    c.configure_mesh()
        .x_desc(chart.x_desc.as_str())
        .y_desc(chart.y_desc.as_str())
        .label_style(LABEL)
        .axis_desc_style(LABEL)
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(*v, ys))
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| err(&x))?;
    let mut marks = Vec::new();
    for (k, line) in chart.lines.iter().enumerate() {
        let color = line_color(line);
        let style = color.stroke_width(2);
        for seg in segments(&line.points, x, y) {
            if line.reference {
                c.draw_series(DashedLineSeries::new(seg, DASH.0, DASH.1, style))
                    .map_err(|x| err(&x))?;
            } else {
                let pixels: Vec<(i32, i32)> = seg.iter().map(|p| c.backend_coord(p)).collect();
                draw_line(&root, &line.look, &pixels, 2).map_err(|x| err(&x))?;
                for at in marker_points(&seg, (k, chart.lines.len())) {
                    draw_marker(&root, &line.look, c.backend_coord(&at), 4).map_err(|x| err(&x))?;
                }
            }
        }
        if let Some((mx, my)) = line.mark {
            let at = c.backend_coord(&(mx.clamp(x.0, x.1), my.clamp(y.0, y.1)));
            marks.push((at, color));
        }
    }
    // Crosses that would cover one another move down (or up, in the lower half) a row.
    let mid = c.backend_coord(&(x.0, 0.5 * (y.0 + y.1))).1;
    for upper in [true, false] {
        let group: Vec<&((i32, i32), RGBColor)> =
            marks.iter().filter(|m| (m.0 .1 <= mid) == upper).collect();
        let at: Vec<(i32, i32)> = group.iter().map(|m| m.0).collect();
        let step = if upper { 13 } else { -13 };
        for (m, p) in group.iter().zip(spread(&at, 13, step)) {
            root.draw(&Cross::new(p, 6, m.1.stroke_width(2)))
                .map_err(|x| err(&x))?;
        }
    }
    let area = PixelBox::of_area(c.plotting_area());
    let legend = draw_legend(&column, &legend, area.y0).map_err(|x| err(&x))?;
    root.present().map_err(|x| err(&x))?;
    Ok(Layout {
        plots: vec![area],
        legend,
    })
}

/// Where line `k` of `n` carries its markers: eight points evenly spaced along it by index,
/// staggered by line so that curves on top of one another each show their markers.
fn marker_points(seg: &[(f64, f64)], (k, n): (usize, usize)) -> Vec<(f64, f64)> {
    let len = seg.len() as f64;
    (0..8)
        .map(|j| (len * (j as f64 + (k as f64 + 0.5) / n.max(1) as f64) / 8.0) as usize)
        .filter_map(|i| seg.get(i).copied())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_outside_the_window_break_the_line() {
        let p = [
            (0.0, 0.0),
            (1.0, 5.0),
            (2.0, 0.5),
            (3.0, 0.7),
            (4.0, f64::NAN),
        ];
        let s = segments(&p, (0.0, 4.0), (0.0, 1.0));
        assert_eq!(s, vec![vec![(0.0, 0.0)], vec![(2.0, 0.5), (3.0, 0.7)]]);
    }
}
