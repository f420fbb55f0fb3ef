//! The regions as chart inputs: sampled grids turned into the shaded cells and boundaries
//! that `timestep-charts` draws (feature `charts`).
use crate::plot::{MethodRegions, PlotWindow};
use crate::region::RegionGrid;
use crate::StabilityError;
use std::path::Path;
use timestep_charts::{
    plot_regions, Cell, LineChart, LogLogChart, RegionFigure, RegionLayer, RegionPanel, RegionSide,
};

/// Horizontal runs of stable grid points as cells (compact SVG).
fn stable_runs(grid: &RegionGrid) -> Vec<Cell> {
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

/// A method's grid as a layer: its stable cells shaded (`fill`) and its boundary.
fn layer(name: &str, grid: &RegionGrid, color: usize, fill: bool) -> RegionLayer {
    RegionLayer {
        name: name.to_string(),
        color,
        cells: fill.then(|| stable_runs(grid)),
        boundary: grid.boundary(),
    }
}

/// The complex-plane panel of `layers`.
fn complex_panel(
    title: String,
    layers: Vec<RegionLayer>,
    window: &PlotWindow,
    legend: bool,
) -> RegionPanel {
    RegionPanel {
        title,
        x_desc: "Re z".into(),
        y_desc: "Im z".into(),
        x: window.re,
        y: window.im,
        layers,
        legend,
    }
}

/// The damped-oscillator panel of `layers`.
fn oscillator_panel(
    title: String,
    layers: Vec<RegionLayer>,
    window: &PlotWindow,
    legend: bool,
) -> RegionPanel {
    RegionPanel {
        title,
        x_desc: "w dt".into(),
        y_desc: "zeta".into(),
        x: window.wdt,
        y: window.zeta,
        layers,
        legend,
    }
}

/// Write one method's regions to an SVG: the complex plane (if it has one) beside the
/// damped-oscillator plane, stable points shaded and the boundary `|amplification| = 1` drawn.
pub fn plot_method(
    path: &Path,
    regions: &MethodRegions,
    window: &PlotWindow,
) -> Result<(), StabilityError> {
    let name = &regions.name;
    let left = match &regions.complex {
        Some(grid) => RegionSide::Panel(complex_panel(
            format!("{name}: |R(z)| <= 1, z = lambda dt"),
            vec![layer(name, grid, 0, true)],
            window,
            false,
        )),
        None => RegionSide::Message(format!("{name}: partitioned, no first-order form")),
    };
    let right = RegionSide::Panel(oscillator_panel(
        format!("{name}: damped oscillator, rho <= 1"),
        vec![layer(name, &regions.oscillator, 0, true)],
        window,
        false,
    ));
    let figure = RegionFigure {
        size: (1000, 460),
        left,
        right,
    };
    Ok(plot_regions(path, &figure)?)
}

/// Write the boundaries of several methods' regions over each other to one SVG.
pub fn plot_overlay(
    path: &Path,
    methods: &[MethodRegions],
    window: &PlotWindow,
) -> Result<(), StabilityError> {
    let complex = methods
        .iter()
        .enumerate()
        .filter_map(|(k, m)| {
            m.complex
                .as_ref()
                .map(|grid| layer(&m.name, grid, k, false))
        })
        .collect();
    let oscillator = methods
        .iter()
        .enumerate()
        .map(|(k, m)| layer(&m.name, &m.oscillator, k, false))
        .collect();
    let figure = RegionFigure {
        size: (1200, 560),
        left: RegionSide::Panel(complex_panel(
            "stability boundaries, z = lambda dt".into(),
            complex,
            window,
            true,
        )),
        right: RegionSide::Panel(oscillator_panel(
            "damped oscillator boundaries".into(),
            oscillator,
            window,
            true,
        )),
    };
    Ok(plot_regions(path, &figure)?)
}

/// Write `chart` as an SVG, log scale on both axes, to `path` (`timestep_charts::plot_log_log`,
/// its error as a [`StabilityError`]).
pub fn plot_log_log(path: &Path, chart: &LogLogChart) -> Result<(), StabilityError> {
    Ok(timestep_charts::plot_log_log(path, chart)?)
}

/// Write `chart` as an SVG to `path` (`timestep_charts::plot_lines`, its error as a
/// [`StabilityError`]).
pub fn plot_lines(path: &Path, chart: &LineChart) -> Result<(), StabilityError> {
    Ok(timestep_charts::plot_lines(path, chart)?)
}
