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

/// Whether the grid point nearest to `(x, y)` is stable (`None` outside the grid).
fn stable_at(grid: &RegionGrid, (x, y): (f64, f64)) -> Option<bool> {
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    let index = |v: f64, axis: &[f64], n: usize| {
        let t = (v - axis[0]) / (axis[n - 1] - axis[0]) * (n - 1) as f64;
        (t >= -0.5 && t <= n as f64 - 0.5).then(|| (t.round() as usize).min(n - 1))
    };
    let (i, j) = (index(x, &grid.xs, nx)?, index(y, &grid.ys, ny)?);
    Some(grid.at(i, j) <= 1.0 + crate::STABLE_TOL)
}

/// Spacing of the stable-side ticks along a boundary and their length, as fractions of the
/// window (each axis scaled to 1).
const TICK_SPACING: f64 = 0.05;
const TICK_LENGTH: f64 = 0.025;

/// Short segments from points along each boundary of `grid` into its stable side: normal to
/// the boundary, every [`TICK_SPACING`] of its length, kept where the grid is stable at the
/// tick's end and unstable at the mirrored end (so a tick never guesses a side).
fn stable_ticks(grid: &RegionGrid) -> Vec<[(f64, f64); 2]> {
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    let (sx, sy) = (grid.xs[nx - 1] - grid.xs[0], grid.ys[ny - 1] - grid.ys[0]);
    let mut ticks = Vec::new();
    for line in grid.boundary() {
        let mut next = TICK_SPACING / 2.0;
        let mut walked = 0.0;
        for w in line.windows(2) {
            let (du, dv) = ((w[1].0 - w[0].0) / sx, (w[1].1 - w[0].1) / sy);
            let len = du.hypot(dv);
            if len == 0.0 {
                continue;
            }
            while walked + len >= next {
                let t = (next - walked) / len;
                let p = (
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                );
                let n = (-dv / len * TICK_LENGTH * sx, du / len * TICK_LENGTH * sy);
                let (a, b) = ((p.0 + n.0, p.1 + n.1), (p.0 - n.0, p.1 - n.1));
                match (stable_at(grid, a), stable_at(grid, b)) {
                    (Some(true), Some(false)) => ticks.push([p, a]),
                    (Some(false), Some(true)) => ticks.push([p, b]),
                    _ => {}
                }
                next += TICK_SPACING;
            }
            walked += len;
        }
    }
    ticks
}

/// A method's grid as a layer: its stable cells shaded (`fill`), its boundary and ticks on
/// the boundary's stable side.
fn layer(name: &str, grid: &RegionGrid, color: usize, fill: bool) -> RegionLayer {
    RegionLayer {
        name: name.to_string(),
        color,
        cells: fill.then(|| stable_runs(grid)),
        boundary: grid.boundary(),
        stable_ticks: stable_ticks(grid),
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
        size: (1400, 600),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::region::complex_region;

    /// Ticks of `method`'s complex-plane region, and `|R(z)|` at each tick's end.
    fn tick_ends(method: &str, radius: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        let m = timestep_integrators::by_name(method).unwrap();
        let grid = complex_region(m.as_ref(), (-5.0, 3.0), (-4.0, 4.0), 81, 81)
            .unwrap()
            .unwrap();
        let ticks = stable_ticks(&grid);
        assert!(ticks.len() > 10, "{method}: {} ticks", ticks.len());
        ticks.iter().map(|t| radius(t[1].0, t[1].1)).collect()
    }

    #[test]
    fn ticks_point_into_the_stable_side_inside_for_forward_euler_outside_for_backward_euler() {
        // Forward Euler: R = 1 + z, stable inside the circle |1 + z| = 1.
        for r in tick_ends("forward-euler", |x, y| (1.0 + x).hypot(y)) {
            assert!(r < 1.0, "forward-euler tick ends at |R| = {r}");
        }
        // Backward Euler: R = 1 / (1 - z), stable outside the circle |1 - z| = 1.
        for r in tick_ends("backward-euler", |x, y| 1.0 / (1.0 - x).hypot(y)) {
            assert!(r < 1.0, "backward-euler tick ends at |R| = {r}");
        }
    }
}
