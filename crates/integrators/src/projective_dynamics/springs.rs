//! The springs' side of projective dynamics: the local step (each spring's projection), the
//! pinned ends' share of the right-hand side, and the incremental potential L-BFGS minimises.
use super::global::PINNED;
use timestep_model::DampedSpring;

/// One spring as the iterations read it.
#[derive(Debug, Clone, Copy)]
struct Term {
    /// Particles.
    i: usize,
    j: usize,
    /// Rows of the global matrix, or [`PINNED`].
    row_i: usize,
    row_j: usize,
    k: f64,
    c: f64,
    rest_length: f64,
}

/// The springs, with their start-of-step vectors.
pub(crate) struct SpringTerms {
    terms: Vec<Term>,
    nf: usize,
    /// `d_s^n = x_i - x_j` at the start of the step, flat `3 n_springs`.
    start: Vec<f64>,
    /// `d_s^n / |d_s^n|` (0 for coincident ends), flat.
    start_dir: Vec<f64>,
    /// `1 / h` of the current step.
    inv_h: f64,
}

impl SpringTerms {
    /// The springs on the rows of `free_index` (`nf` free particles).
    pub fn new(springs: &[DampedSpring], free_index: &[usize], nf: usize) -> Self {
        let terms: Vec<Term> = springs
            .iter()
            .map(|s| Term {
                i: s.spring.i,
                j: s.spring.j,
                row_i: free_index[s.spring.i],
                row_j: free_index[s.spring.j],
                k: s.spring.k,
                c: s.c,
                rest_length: s.spring.rest_length,
            })
            .collect();
        let n = 3 * terms.len();
        Self {
            terms,
            nf,
            start: vec![0.0; n],
            start_dir: vec![0.0; n],
            inv_h: 0.0,
        }
    }

    /// End `p` (particle, row) of a spring at the iterate: `X` for a free particle, `x` for a
    /// pinned one.
    #[inline]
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
        for (s, t) in self.terms.iter().enumerate() {
            let d: [f64; 3] = std::array::from_fn(|c| x[3 * t.i + c] - x[3 * t.j + c]);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let inv = if l > 0.0 { 1.0 / l } else { 0.0 };
            for (c, &dc) in d.iter().enumerate() {
                self.start[3 * s + c] = dc;
                self.start_dir[3 * s + c] = dc * inv;
            }
            let w = t.k + t.c * self.inv_h;
            for (row, pinned) in [(t.row_i, t.j), (t.row_j, t.i)] {
                if row != PINNED && t.row_of(pinned) == PINNED {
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
        for (s, t) in self.terms.iter().enumerate() {
            let (a, b) = (self.end(xs, x, t.i, t.row_i), self.end(xs, x, t.j, t.row_j));
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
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
            let ch = t.c * self.inv_h;
            for c in 0..3 {
                let target = t.k * (t.rest_length * n[c]) + ch * (d[c] - along * n[c]);
                if t.row_i != PINNED {
                    rhs[c * nf + t.row_i] += target;
                }
                if t.row_j != PINNED {
                    rhs[c * nf + t.row_j] -= target;
                }
            }
        }
    }

    /// The springs' share of backward Euler's incremental potential at `xs`, with damping as
    /// a dissipation potential along the start direction: `k/2 (|d| - L)^2 +
    /// c/(2h) ((d - d^n) . n^n)^2` per spring; its gradient is added to `grad`.
    pub fn energy_and_gradient(&self, xs: &[f64], x: &[f64], grad: &mut [f64]) -> f64 {
        let nf = self.nf;
        let mut energy = 0.0;
        for (s, t) in self.terms.iter().enumerate() {
            let (a, b) = (self.end(xs, x, t.i, t.row_i), self.end(xs, x, t.j, t.row_j));
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            // Elastic gradient k (|d| - L) d / |d| (k d for L = 0 or coincident ends).
            let scale = if t.rest_length == 0.0 {
                energy += 0.5 * t.k * (l * l);
                t.k
            } else {
                let e = l - t.rest_length;
                energy += 0.5 * t.k * (e * e);
                if l > 0.0 {
                    t.k * e / l
                } else {
                    0.0
                }
            };
            let (dn, un) = (
                &self.start[3 * s..3 * s + 3],
                &self.start_dir[3 * s..3 * s + 3],
            );
            let r = (d[0] - dn[0]) * un[0] + (d[1] - dn[1]) * un[1] + (d[2] - dn[2]) * un[2];
            let ch = t.c * self.inv_h;
            energy += 0.5 * ch * (r * r);
            for c in 0..3 {
                let g = scale * d[c] + ch * r * un[c];
                if t.row_i != PINNED {
                    grad[c * nf + t.row_i] += g;
                }
                if t.row_j != PINNED {
                    grad[c * nf + t.row_j] -= g;
                }
            }
        }
        energy
    }
}

impl Term {
    /// The row of end `p` of this spring.
    fn row_of(&self, p: usize) -> usize {
        if p == self.i {
            self.row_i
        } else {
            self.row_j
        }
    }
}
