//! Region figures: two panels side by side, each with shaded cells, boundary lines and ticks
//! on the stable side of each boundary, on linear axes (the stability regions of `timestep
//! stability`); the legend of both panels in a column to their right.
use crate::error::ChartError;
use crate::layout::{Layout, PixelBox};
use crate::legend::{draw_legend, hidden_under, legend_width, LegendEntry, Swatch};
use crate::look::{draw_line, draw_marker, Look};
use crate::style::{captioned, palette, CAPTION, GREY, LABEL, MARGIN};
use crate::ticks::tick_label;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// An axis-aligned cell `[(x0, y0), (x1, y1)]` in data coordinates.
pub type Cell = [(f64, f64); 2];

/// One layer of a [`RegionPanel`]: a shaded area and its boundary, in one colour.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionLayer {
    /// Legend entry (drawn when the panel has a legend and the layer a boundary).
    pub name: String,
    /// Its colour, marker and dash.
    pub look: Look,
    /// Cells shaded in the layer's colour at 30% (none: outline only).
    pub cells: Option<Vec<Cell>>,
    /// Boundary polylines, drawn 2 px wide.
    pub boundary: Vec<Vec<(f64, f64)>>,
    /// Short segments from a boundary point into the stable side, drawn 1 px wide in the
    /// layer's colour (which side of the boundary is stable, without shading).
    pub stable_ticks: Vec<[(f64, f64); 2]>,
}

/// One panel: layers on linear axes, axis lines through zero when zero is inside.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionPanel {
    /// Caption.
    pub title: String,
    /// x-axis label.
    pub x_desc: String,
    /// y-axis label.
    pub y_desc: String,
    /// x window.
    pub x: (f64, f64),
    /// y window.
    pub y: (f64, f64),
    /// Layers: all shadings first, then all boundaries, in this order.
    pub layers: Vec<RegionLayer>,
    /// Its layers in the figure's legend (a column right of both panels).
    pub legend: bool,
}

/// What one half of a [`RegionFigure`] shows.
#[derive(Debug, Clone, PartialEq)]
pub enum RegionSide {
    /// A panel of regions.
    Panel(RegionPanel),
    /// A line of text instead (e.g. why there is no panel).
    Message(String),
}

/// Two halves side by side, written as one SVG.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionFigure {
    /// Size in pixels; the halves share its width less the legend column.
    pub size: (u32, u32),
    /// The left half.
    pub left: RegionSide,
    /// The right half.
    pub right: RegionSide,
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The panels of `figure` that have their layers in the legend.
fn legend_panels(figure: &RegionFigure) -> Vec<(&'static str, &RegionPanel)> {
    [("left", &figure.left), ("right", &figure.right)]
        .into_iter()
        .filter_map(|(side, s)| match s {
            RegionSide::Panel(p) if p.legend => Some((side, p)),
            _ => None,
        })
        .collect()
}

/// One entry per layer name (with a boundary) over the legend panels; a layer whose boundary
/// a later layer's covers (the same curve) says which one hides it, and in which panel unless
/// in both.
fn entries(figure: &RegionFigure) -> Vec<LegendEntry> {
    let panels = legend_panels(figure);
    let mut out: Vec<LegendEntry> = Vec::new();
    let mut notes: Vec<Vec<(&str, String)>> = Vec::new();
    for (side, panel) in &panels {
        let curves: Vec<Vec<(f64, f64)>> =
            panel.layers.iter().map(|l| l.boundary.concat()).collect();
        let tol = (
            1e-3 * (panel.x.1 - panel.x.0).abs(),
            1e-3 * (panel.y.1 - panel.y.0).abs(),
        );
        let hidden = hidden_under(&curves, tol);
        for (layer, under) in panel.layers.iter().zip(hidden) {
            if layer.boundary.is_empty() {
                continue;
            }
            let k = match out.iter().position(|e| e.name == layer.name) {
                Some(k) => k,
                None => {
                    out.push(LegendEntry {
                        name: layer.name.clone(),
                        color: palette(layer.look.color),
                        swatch: Swatch::Method(layer.look),
                        note: None,
                    });
                    notes.push(Vec::new());
                    out.len() - 1
                }
            };
            if let Some(j) = under {
                notes[k].push((side, panel.layers[j].name.clone()));
            }
        }
    }
    for (e, n) in out.iter_mut().zip(notes) {
        e.note = match n.as_slice() {
            [] => None,
            [(_, a)] if panels.len() == 1 => Some(format!("hidden under {a}")),
            [(_, a), (_, b)] if a == b => Some(format!("hidden under {a}")),
            _ => Some(format!(
                "hidden under {}",
                n.iter()
                    .map(|(side, name)| format!("{name} ({side})"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        };
    }
    out
}

/// Draw `panel` in `area`; returns its plot area's box.
fn draw_panel(area: &Area, panel: &RegionPanel) -> Result<PixelBox, String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let (x, y) = (panel.x, panel.y);
    let below = captioned(area, &panel.title).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&below)
        .margin(MARGIN)
        .x_label_area_size(46)
        .y_label_area_size(60)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|x| e(&x))?;
    let (xs, ys) = (x.1 - x.0, y.1 - y.0);
    chart
        .configure_mesh()
        .x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .label_style(LABEL)
        .axis_desc_style(LABEL)
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(*v, ys))
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| e(&x))?;
    for layer in &panel.layers {
        if let Some(cells) = &layer.cells {
            let style = palette(layer.look.color).mix(0.3).filled();
            chart
                .draw_series(cells.iter().map(|r| Rectangle::new(*r, style)))
                .map_err(|x| e(&x))?;
        }
    }
    if x.0 < 0.0 && x.1 > 0.0 {
        chart
            .draw_series(LineSeries::new([(0.0, y.0), (0.0, y.1)], GREY))
            .map_err(|x| e(&x))?;
    }
    if y.0 < 0.0 && y.1 > 0.0 {
        chart
            .draw_series(LineSeries::new([(x.0, 0.0), (x.1, 0.0)], GREY))
            .map_err(|x| e(&x))?;
    }
    let root = area;
    let origin = root.get_base_pixel();
    let n = panel.layers.len();
    for (k, layer) in panel.layers.iter().enumerate() {
        let color = palette(layer.look.color);
        chart
            .draw_series(
                layer
                    .stable_ticks
                    .iter()
                    .map(|t| PathElement::new(t.to_vec(), color.stroke_width(1))),
            )
            .map_err(|x| e(&x))?;
        for line in &layer.boundary {
            let pixels: Vec<(i32, i32)> = line
                .iter()
                .map(|p| {
                    let (px, py) = chart.backend_coord(p);
                    (px - origin.0, py - origin.1)
                })
                .collect();
            draw_line(root, &layer.look, &pixels, 2).map_err(|x| e(&x))?;
            for at in along(&pixels, (k, n)) {
                draw_marker(root, &layer.look, at, 4).map_err(|x| e(&x))?;
            }
        }
    }
    Ok(PixelBox::of_area(chart.plotting_area()))
}

/// Where layer `k` of `n` puts markers on a boundary (pixels): every 160 px of its length,
/// the first one staggered by layer so that boundaries on top of one another show each one.
fn along(line: &[(i32, i32)], (k, n): (usize, usize)) -> Vec<(i32, i32)> {
    const SPACING: f64 = 160.0;
    let mut next = SPACING * (k as f64 + 0.5) / n.max(1) as f64;
    let (mut walked, mut out) = (0.0, Vec::new());
    for w in line.windows(2) {
        let len = ((w[1].0 - w[0].0) as f64).hypot((w[1].1 - w[0].1) as f64);
        while len > 0.0 && walked + len >= next {
            let t = (next - walked) / len;
            out.push((
                w[0].0 + (t * (w[1].0 - w[0].0) as f64).round() as i32,
                w[0].1 + (t * (w[1].1 - w[0].1) as f64).round() as i32,
            ));
            next += SPACING;
        }
        walked += len;
    }
    out
}

/// Draw one half; returns its plot area's box, if it is a panel.
fn draw_side(area: &Area, side: &RegionSide, height: u32) -> Result<Option<PixelBox>, String> {
    match side {
        RegionSide::Panel(panel) => draw_panel(area, panel).map(Some),
        RegionSide::Message(text) => {
            // One line per part after a ": ", so that a long message stays in its half.
            let parts: Vec<&str> = text.splitn(2, ": ").collect();
            for (k, part) in parts.iter().enumerate() {
                let at = (40, height as i32 / 2 - 10 + 26 * k as i32);
                let line = if k + 1 < parts.len() {
                    format!("{part}:")
                } else {
                    part.to_string()
                };
                area.draw(&Text::new(line, at, CAPTION))
                    .map_err(|x| x.to_string())?;
            }
            Ok(None)
        }
    }
}

/// Write `figure` as an SVG to `path`.
pub fn plot_regions(path: &Path, figure: &RegionFigure) -> Result<(), ChartError> {
    let layout = draw(path, figure).map_err(|x| ChartError::new(path, x))?;
    layout.record(path)
}

/// Draw `figure` into the SVG at `path`; returns where its panels and legend went.
fn draw(path: &Path, figure: &RegionFigure) -> Result<Layout, String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let legend = entries(figure);
    let column = if legend.is_empty() {
        0
    } else {
        legend_width(&legend)
    };
    let root = SVGBackend::new(path, figure.size).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (panels, right_column) = root.split_horizontally(figure.size.0.saturating_sub(column));
    let (left, right) = panels.split_horizontally(figure.size.0.saturating_sub(column) / 2);
    let mut plots = Vec::new();
    plots.extend(draw_side(&left, &figure.left, figure.size.1)?);
    plots.extend(draw_side(&right, &figure.right, figure.size.1)?);
    let top = plots.first().map_or(MARGIN as i32, |p| p.y0);
    let legend = draw_legend(&right_column, &legend, top).map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(Layout { plots, legend })
}
