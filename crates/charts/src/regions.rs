//! Region figures: two panels side by side, each with shaded cells and boundary lines on
//! linear axes (the stability regions of `timestep stability`).
use crate::error::ChartError;
use crate::style::{draw_legend, palette, CAPTION, GREY, MARGIN};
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
    /// Index into the palette.
    pub color: usize,
    /// Cells shaded in the layer's colour at 30% (none: outline only).
    pub cells: Option<Vec<Cell>>,
    /// Boundary polylines, drawn 2 px wide.
    pub boundary: Vec<Vec<(f64, f64)>>,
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
    /// A legend in the upper left corner.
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
    /// Size in pixels; each half is `size.0 / 2` wide.
    pub size: (u32, u32),
    /// The left half.
    pub left: RegionSide,
    /// The right half.
    pub right: RegionSide,
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn draw_panel(area: &Area, panel: &RegionPanel) -> Result<(), String> {
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let (x, y) = (panel.x, panel.y);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, CAPTION)
        .margin(MARGIN)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .light_line_style(WHITE)
        .draw()
        .map_err(|x| e(&x))?;
    for layer in &panel.layers {
        if let Some(cells) = &layer.cells {
            let style = palette(layer.color).mix(0.3).filled();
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
    for layer in &panel.layers {
        let color = palette(layer.color);
        let style = color.stroke_width(2);
        let mut labelled = false;
        for line in &layer.boundary {
            let anno = chart
                .draw_series(LineSeries::new(line.iter().copied(), style))
                .map_err(|x| e(&x))?;
            if panel.legend && !labelled {
                anno.label(layer.name.as_str())
                    .legend(move |(px, py)| PathElement::new(vec![(px, py), (px + 18, py)], color));
                labelled = true;
            }
        }
    }
    if panel.legend {
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(|x| e(&x))?;
    }
    Ok(())
}

fn draw_side(area: &Area, side: &RegionSide, height: u32) -> Result<(), String> {
    match side {
        RegionSide::Panel(panel) => draw_panel(area, panel),
        RegionSide::Message(text) => area
            .draw(&Text::new(
                text.as_str(),
                (40, height as i32 / 2 - 10),
                CAPTION,
            ))
            .map_err(|x| x.to_string()),
    }
}

/// Write `figure` as an SVG to `path`.
pub fn plot_regions(path: &Path, figure: &RegionFigure) -> Result<(), ChartError> {
    let err = |x: String| ChartError::new(path, x);
    let root = SVGBackend::new(path, figure.size).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(x.to_string()))?;
    let (left, right) = root.split_horizontally(figure.size.0 / 2);
    draw_side(&left, &figure.left, figure.size.1).map_err(err)?;
    draw_side(&right, &figure.right, figure.size.1).map_err(err)?;
    root.present().map_err(|x| err(x.to_string()))
}
