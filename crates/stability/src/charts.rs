//! The regions as chart inputs: sampled grids turned into the shaded cells and boundaries
//! that `timestep-charts` draws (feature `charts`).
use crate::plot::{MethodRegions, PlotWindow};
use crate::region::RegionGrid;
use crate::StabilityError;
use std::path::Path;
use std::sync::OnceLock;
use timestep_charts::{
    plot_regions, Cell, Family, LineChart, LogLogChart, Look, RegionFigure, RegionLayer,
    RegionPanel, RegionSide, PALETTE,
};
use timestep_integrators::MethodKind;

/// The position-based methods (their own family in the charts; `MethodKind::Implicit` in the
/// registry).
const POSITION_BASED: [&str; 2] = ["xpbd", "projective-dynamics"];

/// Every method the charts know, in look order: the registry's fixed-step methods, then the
/// embedded pairs; each with its family.
pub fn chart_methods() -> &'static [(&'static str, Family)] {
    static METHODS: OnceLock<Vec<(&'static str, Family)>> = OnceLock::new();
    METHODS.get_or_init(|| {
        let fixed = timestep_integrators::registry().into_iter().map(|m| {
            let info = m.info();
            let family = match info.kind {
                _ if POSITION_BASED.contains(&info.name) => Family::PositionBased,
                MethodKind::Explicit => Family::Explicit,
                MethodKind::Symplectic => Family::Symplectic,
                MethodKind::Implicit => Family::Implicit,
            };
            (info.name, family)
        });
        let pairs = timestep_integrators::pair_names()
            .into_iter()
            .map(|name| (name, Family::ErrorControlled));
        fixed.chain(pairs).collect()
    })
}

/// How every chart draws the method (or variant) called `name`: colour `k` of the palette for
/// the `k`-th of [`chart_methods`] with its family's marker and dash. A variant (`xpbd x6`,
/// `projective-dynamics by iterations`: a method's name, a space, more) keeps its method's
/// family and takes a spare colour (after the methods', chosen by its name); any other name
/// gets the last colour as an explicit method.
pub fn method_look(name: &str) -> Look {
    let methods = chart_methods();
    if let Some(k) = methods.iter().position(|(m, _)| *m == name) {
        return Look::new(k, methods[k].1);
    }
    let spares = PALETTE.len().saturating_sub(methods.len()).max(1);
    let spare = name
        .bytes()
        .fold(0usize, |h, b| h.wrapping_mul(31).wrapping_add(b as usize));
    let color = methods.len() + spare % spares;
    match name
        .split_once(' ')
        .and_then(|(base, _)| methods.iter().find(|(m, _)| *m == base))
    {
        Some((_, family)) => Look::new(color, *family),
        None => Look::new(PALETTE.len() - 1, Family::Explicit),
    }
}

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
fn layer(name: &str, grid: &RegionGrid, fill: bool) -> RegionLayer {
    RegionLayer {
        name: name.to_string(),
        look: method_look(name),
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
            vec![layer(name, grid, true)],
            window,
            false,
        )),
        None => RegionSide::Message(format!("{name}: partitioned, no first-order form")),
    };
    let right = RegionSide::Panel(oscillator_panel(
        format!("{name}: damped oscillator, rho <= 1"),
        vec![layer(name, &regions.oscillator, true)],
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
        .filter_map(|m| m.complex.as_ref().map(|grid| layer(&m.name, grid, false)))
        .collect();
    let oscillator = methods
        .iter()
        .map(|m| layer(&m.name, &m.oscillator, false))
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

    /// CIELAB (D65) of an sRGB colour.
    fn lab((r, g, b): (u8, u8, u8)) -> [f64; 3] {
        let lin = |c: u8| {
            let c = c as f64 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let (r, g, b) = (lin(r), lin(g), lin(b));
        let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
        let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
        let f = |t: f64| {
            if t > 216.0 / 24389.0 {
                t.cbrt()
            } else {
                (24389.0 / 27.0 * t + 16.0) / 116.0
            }
        };
        [
            116.0 * f(y) - 16.0,
            500.0 * (f(x) - f(y)),
            200.0 * (f(y) - f(z)),
        ]
    }

    /// The CIEDE2000 colour difference (Sharma, Wu and Dalal, Color Res. Appl. 30, 2005).
    fn ciede2000(p: [f64; 3], q: [f64; 3]) -> f64 {
        let (deg, rad) = (f64::to_degrees, f64::to_radians);
        let c7 = |c: f64| (c.powi(7) / (c.powi(7) + 25f64.powi(7))).sqrt();
        let cbar = 0.5 * (p[1].hypot(p[2]) + q[1].hypot(q[2]));
        let g = 0.5 * (1.0 - c7(cbar));
        let (a1, a2) = ((1.0 + g) * p[1], (1.0 + g) * q[1]);
        let (c1, c2) = (a1.hypot(p[2]), a2.hypot(q[2]));
        let hue = |a: f64, b: f64| {
            if a == 0.0 && b == 0.0 {
                0.0
            } else {
                deg(b.atan2(a)).rem_euclid(360.0)
            }
        };
        let (h1, h2) = (hue(a1, p[2]), hue(a2, q[2]));
        let mut dh = h2 - h1;
        if c1 * c2 == 0.0 {
            dh = 0.0;
        } else if dh > 180.0 {
            dh -= 360.0;
        } else if dh < -180.0 {
            dh += 360.0;
        }
        let big_dh = 2.0 * (c1 * c2).sqrt() * rad(dh / 2.0).sin();
        let (lbar, cbarp) = (0.5 * (p[0] + q[0]), 0.5 * (c1 + c2));
        let hbar = if c1 * c2 == 0.0 {
            h1 + h2
        } else if (h1 - h2).abs() <= 180.0 {
            0.5 * (h1 + h2)
        } else if h1 + h2 < 360.0 {
            0.5 * (h1 + h2 + 360.0)
        } else {
            0.5 * (h1 + h2 - 360.0)
        };
        let t = 1.0 - 0.17 * rad(hbar - 30.0).cos()
            + 0.24 * rad(2.0 * hbar).cos()
            + 0.32 * rad(3.0 * hbar + 6.0).cos()
            - 0.20 * rad(4.0 * hbar - 63.0).cos();
        let dtheta = 30.0 * (-((hbar - 275.0) / 25.0).powi(2)).exp();
        let rt = -(rad(2.0 * dtheta)).sin() * 2.0 * c7(cbarp);
        let sl = 1.0 + 0.015 * (lbar - 50.0).powi(2) / (20.0 + (lbar - 50.0).powi(2)).sqrt();
        let (sc, sh) = (1.0 + 0.045 * cbarp, 1.0 + 0.015 * cbarp * t);
        let (l, c, h) = ((q[0] - p[0]) / sl, (c2 - c1) / sc, big_dh / sh);
        (l * l + c * c + h * h + rt * c * h).sqrt()
    }

    #[test]
    fn ciede2000_matches_sharmas_test_pairs() {
        // Pairs 1, 7, 17 and 25 of Sharma, Wu and Dalal's table.
        for (p, q, want) in [
            ([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485], 2.0425),
            ([50.0, 0.0, 0.0], [50.0, -1.0, 2.0], 2.3669),
            ([50.0, 2.5, 0.0], [73.0, 25.0, -18.0], 27.1492),
            (
                [60.2574, -34.0099, 36.2677],
                [60.4626, -34.1751, 39.4387],
                1.2644,
            ),
        ] {
            let d = ciede2000(p, q);
            assert!((d - want).abs() < 1e-4, "{p:?} {q:?}: {d}, want {want}");
        }
    }

    /// Colours nearer than this (CIEDE2000) count as near: they never share a marker.
    const NEAR: f64 = 20.0;

    #[test]
    fn every_method_of_the_registry_and_the_pairs_has_a_look_of_its_own() {
        let methods = chart_methods();
        let registry = timestep_integrators::registry();
        assert_eq!(methods.len(), registry.len() + 3, "{methods:?}");
        for pair in ["bs3", "dopri5", "tsit5"] {
            let look = method_look(pair);
            assert_eq!(look.marker, Family::ErrorControlled.marker(), "{pair}");
        }
        for name in POSITION_BASED {
            assert!(methods.contains(&(name, Family::PositionBased)), "{name}");
        }
        // Room for new variants: spare colours after the methods', at least 16 in all.
        assert!(PALETTE.len() >= 16 && PALETTE.len() > methods.len());
        let white = lab((255, 255, 255));
        let reference = lab(timestep_charts::REFERENCE);
        for (i, c) in PALETTE.iter().enumerate() {
            let (w, r) = (ciede2000(lab(*c), white), ciede2000(lab(*c), reference));
            assert!(
                w >= 20.0 && r >= 25.0,
                "colour {i} {c:?}: {w:.1} from white, {r:.1} from the reference"
            );
            for (j, d) in PALETTE[..i].iter().enumerate() {
                let e = ciede2000(lab(*c), lab(*d));
                assert!(e >= 10.0, "colours {j} and {i}: CIEDE2000 {e:.1}");
            }
        }
        let looks: Vec<(&str, Look)> = methods.iter().map(|(m, _)| (*m, method_look(m))).collect();
        for (i, (a, la)) in looks.iter().enumerate() {
            assert_eq!(la.marker, methods[i].1.marker(), "{a}");
            assert_eq!(la.dash, methods[i].1.dash(), "{a}");
            for (b, lb) in &looks[..i] {
                assert_ne!(la, lb, "{a} and {b} share a look");
                let e = ciede2000(lab(la.rgb()), lab(lb.rgb()));
                assert!(
                    e >= NEAR || la.marker != lb.marker,
                    "{a} and {b}: near colours (CIEDE2000 {e:.1}) with one marker"
                );
            }
        }
        // A variant keeps its method's family and takes a spare colour.
        let variant = method_look("projective-dynamics by iterations");
        assert_eq!(variant.marker, Family::PositionBased.marker());
        assert!(variant.color >= methods.len());
    }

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
