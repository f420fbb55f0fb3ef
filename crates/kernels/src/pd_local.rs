//! Projective dynamics' springs over [`SpringArrays`]: the local step (each spring's
//! projection, added to the global step's right-hand side), the pinned ends' share of that
//! right-hand side, and the springs' share of the incremental potential L-BFGS minimises.
//!
//! The iterate `xs` holds the free particles' positions by row, one component after the
//! other (`X_0 .. X_nf, Y_0 .., Z_0 ..`); pinned particles have no row ([`PINNED`]) and are read
//! from the flat positions `x`. Every loop runs over the springs in scene order.
use crate::SpringArrays;

/// The row of a particle that has none (pinned).
pub const PINNED: usize = usize::MAX;

/// The springs of a projective dynamics step, with their start-of-step vectors.
#[derive(Debug, Clone)]
pub struct PdSprings {
    springs: SpringArrays,
    /// Row of each particle in the global matrix, or [`PINNED`].
    row: Vec<usize>,
    nf: usize,
    /// `d_s^n = x_i - x_j` at the start of the step, flat `3 n_springs`.
    start: Vec<f64>,
    /// `d_s^n / |d_s^n|` (0 for coincident ends), flat.
    start_dir: Vec<f64>,
    /// `1 / h` of the current step.
    inv_h: f64,
}

impl PdSprings {
    /// `springs` on the rows `row` (one per particle, [`PINNED`] for a pinned one) of `nf`
    /// free particles.
    pub fn new(springs: SpringArrays, row: Vec<usize>, nf: usize) -> Self {
        let n = 3 * springs.len();
        Self {
            springs,
            row,
            nf,
            start: vec![0.0; n],
            start_dir: vec![0.0; n],
            inv_h: 0.0,
        }
    }

    /// Spring `s`'s particles and rows.
    #[inline(always)]
    fn ends(&self, s: usize) -> (usize, usize, usize, usize) {
        let (i, j) = (self.springs.i[s] as usize, self.springs.j[s] as usize);
        (i, j, self.row[i], self.row[j])
    }

    /// End `p` (particle, row) of a spring at the iterate: `X` for a free particle, `x` for a
    /// pinned one.
    #[inline(always)]
    fn end(&self, xs: &[f64], x: &[f64], p: usize, row: usize) -> [f64; 3] {
        if row == PINNED {
            [x[3 * p], x[3 * p + 1], x[3 * p + 2]]
        } else {
            let nf = self.nf;
            [xs[row], xs[nf + row], xs[2 * nf + row]]
        }
    }

    /// Start a step of length `h` from positions `x`: the springs' start vectors, and the
    /// pinned ends' coupling `(k + c/h) x_pinned` added to `base`.
    pub fn start_step(&mut self, x: &[f64], h: f64, base: &mut [f64]) {
        self.inv_h = 1.0 / h;
        let nf = self.nf;
        for s in 0..self.springs.len() {
            let (i, j, row_i, row_j) = self.ends(s);
            let d: [f64; 3] = std::array::from_fn(|c| x[3 * i + c] - x[3 * j + c]);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let inv = if l > 0.0 { 1.0 / l } else { 0.0 };
            for (c, &dc) in d.iter().enumerate() {
                self.start[3 * s + c] = dc;
                self.start_dir[3 * s + c] = dc * inv;
            }
            let w = self.springs.k[s] + self.springs.c[s] * self.inv_h;
            for (row, other, pinned) in [(row_i, row_j, j), (row_j, row_i, i)] {
                if row != PINNED && other == PINNED {
                    for c in 0..3 {
                        base[c * nf + row] += w * x[3 * pinned + c];
                    }
                }
            }
        }
    }

    /// The local step at the iterate `xs` (pinned ends from `x`), added to `rhs`:
    /// `S_s^T (k p_s + (c/h) q_s)` with `n = d / |d|`, `p_s = L n` and
    /// `q_s = d - ((d - d^n) . n) n`.
    pub fn add_projections(&self, xs: &[f64], x: &[f64], rhs: &mut [f64]) {
        let nf = self.nf;
        let a = &self.springs;
        for s in 0..a.len() {
            let (i, j, row_i, row_j) = self.ends(s);
            let (p, q) = (self.end(xs, x, i, row_i), self.end(xs, x, j, row_j));
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            // Coincident ends: the start direction (0 when that too is degenerate).
            let n = if l > 0.0 {
                [d[0] / l, d[1] / l, d[2] / l]
            } else {
                [
                    self.start_dir[3 * s],
                    self.start_dir[3 * s + 1],
                    self.start_dir[3 * s + 2],
                ]
            };
            let dn = &self.start[3 * s..3 * s + 3];
            let along = (d[0] - dn[0]) * n[0] + (d[1] - dn[1]) * n[1] + (d[2] - dn[2]) * n[2];
            let ch = a.c[s] * self.inv_h;
            for c in 0..3 {
                let target = a.k[s] * (a.rest_length[s] * n[c]) + ch * (d[c] - along * n[c]);
                if row_i != PINNED {
                    rhs[c * nf + row_i] += target;
                }
                if row_j != PINNED {
                    rhs[c * nf + row_j] -= target;
                }
            }
        }
    }

    /// The springs' share of backward Euler's incremental potential at `xs`, with damping as
    /// a dissipation potential along the start direction: `k/2 (|d| - L)^2 +
    /// c/(2h) ((d - d^n) . n^n)^2` per spring; its gradient is added to `grad`.
    pub fn energy_and_gradient(&self, xs: &[f64], x: &[f64], grad: &mut [f64]) -> f64 {
        let nf = self.nf;
        let a = &self.springs;
        let mut energy = 0.0;
        for s in 0..a.len() {
            let (i, j, row_i, row_j) = self.ends(s);
            let (k, rest) = (a.k[s], a.rest_length[s]);
            let (p, q) = (self.end(xs, x, i, row_i), self.end(xs, x, j, row_j));
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            // Elastic gradient k (|d| - L) d / |d| (k d for L = 0 or coincident ends).
            let scale = if rest == 0.0 {
                energy += 0.5 * k * (l * l);
                k
            } else {
                let e = l - rest;
                energy += 0.5 * k * (e * e);
                if l > 0.0 {
                    k * e / l
                } else {
                    0.0
                }
            };
            let (dn, un) = (
                &self.start[3 * s..3 * s + 3],
                &self.start_dir[3 * s..3 * s + 3],
            );
            let r = (d[0] - dn[0]) * un[0] + (d[1] - dn[1]) * un[1] + (d[2] - dn[2]) * un[2];
            let ch = a.c[s] * self.inv_h;
            energy += 0.5 * ch * (r * r);
            for c in 0..3 {
                let g = scale * d[c] + ch * r * un[c];
                if row_i != PINNED {
                    grad[c * nf + row_i] += g;
                }
                if row_j != PINNED {
                    grad[c * nf + row_j] -= g;
                }
            }
        }
        energy
    }
}
