//! Stability regions sampled on grids, and their boundaries by marching squares.
use crate::probe::{first_order_method, oscillator_radius, probed_r};
use crate::StabilityError;
use num_complex::Complex64;
use std::collections::HashMap;
use timestep_integrators::{Integrator, MethodKind};

/// Spectral radius sampled on a grid: `radius[j * xs.len() + i]` at `(xs[i], ys[j])`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionGrid {
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates.
    pub ys: Vec<f64>,
    /// Spectral radius at each point, row by row.
    pub radius: Vec<f64>,
}

fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

impl RegionGrid {
    /// Sample `f(x, y)` on an `nx` by `ny` grid over the given ranges.
    pub fn sample(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        f: &mut dyn FnMut(f64, f64) -> Result<f64, StabilityError>,
    ) -> Result<Self, StabilityError> {
        let xs = linspace(x.0, x.1, nx.max(2));
        let ys = linspace(y.0, y.1, ny.max(2));
        let mut radius = Vec::with_capacity(xs.len() * ys.len());
        for &yv in &ys {
            for &xv in &xs {
                radius.push(f(xv, yv)?);
            }
        }
        Ok(Self { xs, ys, radius })
    }

    /// Spectral radius at grid point `(i, j)`.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.radius[j * self.xs.len() + i]
    }

    /// The stability boundary (`radius = 1`) as polylines.
    pub fn boundary(&self) -> Vec<Vec<(f64, f64)>> {
        contour(self, 1.0)
    }
}

/// A spectral radius as a function of `z = lambda dt`.
pub type ComplexRadius<'a> = Box<dyn Fn(Complex64) -> Result<f64, StabilityError> + 'a>;

/// Spectral radius of one step at `z = lambda dt` for methods whose region lives in the
/// complex plane: the Runge-Kutta `step_ode` on `y' = lambda y`, or, for the implicit
/// methods, the damped oscillator with `w dt = |z|`, `zeta = -Re z / |z|` (anti-damped
/// in the right half-plane). `None` for partitioned methods.
pub fn complex_radius(method: &dyn Integrator) -> Option<ComplexRadius<'_>> {
    let info = method.info();
    if let Some(rk) = first_order_method(info.name) {
        return Some(Box::new(move |z| Ok(probed_r(&rk, z).norm())));
    }
    if info.kind == MethodKind::Implicit {
        return Some(Box::new(move |z: Complex64| {
            let s = z.norm();
            if s == 0.0 {
                return Ok(1.0);
            }
            oscillator_radius(method, s, (-z.re / s).clamp(-1.0, 1.0))
        }));
    }
    None
}

/// The region of `method` over `Re z` in `x` and `Im z` in `y`, or `None` if it has none.
pub fn complex_region(
    method: &dyn Integrator,
    x: (f64, f64),
    y: (f64, f64),
    nx: usize,
    ny: usize,
) -> Result<Option<RegionGrid>, StabilityError> {
    let Some(f) = complex_radius(method) else {
        return Ok(None);
    };
    // Real methods: |R(conj z)| = |R(z)|, so sample |Im z| and reuse.
    let mut cache: HashMap<(u64, u64), f64> = HashMap::new();
    RegionGrid::sample(x, y, nx, ny, &mut |re, im| {
        let key = (re.to_bits(), im.abs().to_bits());
        if let Some(&r) = cache.get(&key) {
            return Ok(r);
        }
        let r = f(Complex64::new(re, im.abs()))?;
        cache.insert(key, r);
        Ok(r)
    })
    .map(Some)
}

/// The region of `method` on the damped oscillator over `w dt` in `x` and `zeta` in `y`.
pub fn oscillator_region(
    method: &dyn Integrator,
    x: (f64, f64),
    y: (f64, f64),
    nx: usize,
    ny: usize,
) -> Result<RegionGrid, StabilityError> {
    RegionGrid::sample(x, y, nx, ny, &mut |s, zeta| {
        oscillator_radius(method, s, zeta)
    })
}

/// A grid edge: horizontal from `(i, j)` to `(i + 1, j)`, or vertical to `(i, j + 1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Edge {
    H(usize, usize),
    V(usize, usize),
}

/// Level-`level` contour of `grid.radius` by marching squares, chained into polylines.
pub fn contour(grid: &RegionGrid, level: f64) -> Vec<Vec<(f64, f64)>> {
    let (nx, ny) = (grid.xs.len(), grid.ys.len());
    let f = |i: usize, j: usize| grid.at(i, j) - level;
    let inside = |i: usize, j: usize| f(i, j) <= 0.0;
    let mut points: HashMap<Edge, (f64, f64)> = HashMap::new();
    let mut point = |e: Edge| -> Edge {
        points.entry(e).or_insert_with(|| {
            let ((i0, j0), (i1, j1)) = match e {
                Edge::H(i, j) => ((i, j), (i + 1, j)),
                Edge::V(i, j) => ((i, j), (i, j + 1)),
            };
            let (a, b) = (f(i0, j0), f(i1, j1));
            let t = if a == b {
                0.5
            } else {
                (a / (a - b)).clamp(0.0, 1.0)
            };
            let (x0, y0) = (grid.xs[i0], grid.ys[j0]);
            let (x1, y1) = (grid.xs[i1], grid.ys[j1]);
            (x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        });
        e
    };
    let mut segments: Vec<(Edge, Edge)> = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let c = [
                inside(i, j),
                inside(i + 1, j),
                inside(i + 1, j + 1),
                inside(i, j + 1),
            ];
            let (bottom, right, top, left) = (
                Edge::H(i, j),
                Edge::V(i + 1, j),
                Edge::H(i, j + 1),
                Edge::V(i, j),
            );
            let mut crossed = Vec::with_capacity(4);
            if c[0] != c[1] {
                crossed.push(bottom);
            }
            if c[1] != c[2] {
                crossed.push(right);
            }
            if c[2] != c[3] {
                crossed.push(top);
            }
            if c[3] != c[0] {
                crossed.push(left);
            }
            match crossed.len() {
                2 => segments.push((point(crossed[0]), point(crossed[1]))),
                4 => {
                    let centre = 0.25 * (f(i, j) + f(i + 1, j) + f(i + 1, j + 1) + f(i, j + 1));
                    let centre_like_00 = (centre <= 0.0) == c[0];
                    for e in [bottom, right, top, left] {
                        point(e);
                    }
                    if centre_like_00 {
                        // Corners 10 and 01 are cut off.
                        segments.push((bottom, right));
                        segments.push((top, left));
                    } else {
                        segments.push((bottom, left));
                        segments.push((right, top));
                    }
                }
                _ => {}
            }
        }
    }
    chain(&segments, &points)
}

/// Join segments sharing edge points into polylines.
fn chain(segments: &[(Edge, Edge)], points: &HashMap<Edge, (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut by_edge: HashMap<Edge, Vec<usize>> = HashMap::new();
    for (k, &(a, b)) in segments.iter().enumerate() {
        by_edge.entry(a).or_default().push(k);
        by_edge.entry(b).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    // Start from open ends first so open curves come out whole, then closed loops.
    let mut order: Vec<usize> = (0..segments.len()).collect();
    order.sort_by_key(|&k| {
        let (a, b) = segments[k];
        usize::from(by_edge[&a].len() > 1 && by_edge[&b].len() > 1)
    });
    for start in order {
        if used[start] {
            continue;
        }
        used[start] = true;
        let (a, b) = segments[start];
        let (mut first, mut last) = (a, b);
        if by_edge[&b].len() == 1 && by_edge[&a].len() > 1 {
            (first, last) = (b, a);
        }
        let mut line = vec![first, last];
        let mut cur = last;
        while let Some(&next) = by_edge[&cur].iter().find(|&&k| !used[k]) {
            used[next] = true;
            let (p, q) = segments[next];
            cur = if p == cur { q } else { p };
            line.push(cur);
        }
        lines.push(line.iter().map(|e| points[e]).collect());
    }
    lines
}
