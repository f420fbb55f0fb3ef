//! Iterative solves on top of a factorization: iterative refinement of an `f32` factor against
//! the `f64` matrix (mixed precision), preconditioned conjugate gradient and preconditioned
//! Richardson iteration (a factor used on another matrix, e.g. the previous step's).
//!
//! Iterative refinement (Wilkinson; Higham, *Accuracy and Stability of Numerical Algorithms*,
//! 2nd ed., ch. 12): with `x_0 = 0`, `r_k = b - A x_k` in `f64`, `x_{k+1} = x_k + M^-1 r_k`
//! where `M = L L^T` is the `f32` factor of `A`. The error contracts by about
//! `cond(A) * eps_f32` per step, so it converges while `cond(A) << 1 / eps_f32 ~ 1.7e7`. The
//! stopping test is the componentwise (Oettli-Prager) backward error
//! `omega = max_i |r_i| / (|A| |x| + |b|)_i` (Higham ch. 7.2), as in LAPACK's `xPORFS`: done
//! at `omega <=` [`MIXED_BACKWARD_ERROR_TARGET`] (`f64` round-off), or when a step fails to
//! halve `omega` (the residual's own round-off floor) with `omega <=`
//! [`MIXED_BACKWARD_ERROR_TOL`]; a step that fails to halve `omega` above that, or
//! [`MAX_REFINEMENT_STEPS`] steps, is a stall (the caller falls back to an `f64` factor).

use faer::dyn_stack::MemStack;
use faer::sparse::linalg::cholesky::{supernodal, LltRef, SymbolicCholeskyRaw};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par};

use super::{LinearSolver, MatrixKind};
use crate::NewtonError;

/// Mixed-precision refinement stops as converged when the componentwise backward error
/// `omega = max_i |b - A x|_i / (|A| |x| + |b|)_i` is at most this, `2^-51 = 4u` (`u` the unit
/// round-off of `f64`): the `f64` Cholesky solve of a diagonal matrix (a rounded square root and
/// two divisions) is within `3u` of the exact solution, and a row's computed residual carries
/// round-off of about `u` times the square root of its nonzeros, so below `4u` another step
/// cannot be told from noise (LAPACK's `xPORFS` stops at `u`, or on a step that fails to halve).
pub const MIXED_BACKWARD_ERROR_TARGET: f64 = 2.0 * f64::EPSILON;

/// When a refinement step fails to halve `omega` (the computed residual has reached its own
/// round-off floor, about `u` times the square root of a row's nonzeros), the solve is accepted if
/// `omega` is at most this, and falls back to the `f64` factorization otherwise. `1e-15 = 9u`:
/// the `f64` Cholesky solve of cloth matrices reaches `omega` of `4e-16` (cloth-8) to `1.1e-15`
/// (cloth-64), also with rows of 1 and 1e8 (docs/newton.md, "Mixed precision: the componentwise
/// stop"), so a mixed solution accepted here has the `f64` solve's backward error in every
/// component, however badly the rows are scaled.
pub const MIXED_BACKWARD_ERROR_TOL: f64 = 1e-15;

/// Refinement steps (corrections after the first `f32` solve) before a mixed solve falls back
/// to the `f64` factorization.
pub const MAX_REFINEMENT_STEPS: usize = 10;

/// A refinement step must multiply the backward error (`omega` for mixed precision, `|r|_inf`
/// for Richardson) by at most this, or the iteration has stopped contracting (the contraction
/// factor is about `cond(A) eps_f32`, so 0.5 means `cond(A)` near `1e7`).
pub const REFINEMENT_CONTRACTION: f64 = 0.5;

/// Buffers of the mixed-precision path, allocated by `set_precision(Mixed)`.
pub(super) struct MixedState {
    /// `f32` values of the factor, on the `f64` Cholesky's symbolic structure.
    pub(super) l32: Vec<f32>,
    /// The matrix of the last `factorize`, rounded to `f32` (what the `f32` factorization reads):
    /// in slot order, or, with `permuted`, the lower triangle of `P A P^T` in its order.
    pub(super) a32: Vec<f32>,
    /// The gather into the permuted lower triangle (supernodal symbolic analyses).
    pub(super) permuted: Option<super::cholesky::PermutedLower>,
    /// The matrix of the last `factorize` in `f64` (residuals; refactorized on a fallback).
    pub(super) a: Vec<f64>,
    /// `f32` right-hand side / correction.
    pub(super) w: Vec<f32>,
}

impl MixedState {
    pub(super) fn new(
        nnz: usize,
        factor_len: usize,
        n: usize,
        permuted: Option<super::cholesky::PermutedLower>,
    ) -> Self {
        let a32_len = permuted.as_ref().map_or(nnz, |p| p.source.len());
        Self {
            l32: vec![0.0; factor_len],
            a32: vec![0.0; a32_len],
            permuted,
            a: vec![0.0; nnz],
            w: vec![0.0; n],
        }
    }
}

/// `n`-vectors of the iterative solves, allocated with the solver.
pub(super) struct IterWork {
    /// Copy of the right-hand side.
    pub(super) b: Vec<f64>,
    /// Residual.
    pub(super) r: Vec<f64>,
    /// Preconditioned residual / correction.
    pub(super) z: Vec<f64>,
    /// CG search direction; `|A| |x| + |b|` of the componentwise stop.
    pub(super) p: Vec<f64>,
    /// `A p`.
    pub(super) q: Vec<f64>,
}

impl IterWork {
    pub(super) fn new(n: usize) -> Self {
        Self {
            b: vec![0.0; n],
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
        }
    }
}

/// How a refinement loop ended.
enum Refinement {
    /// Met the tolerance after this many corrections beyond the first solve.
    Converged(usize),
    /// Stopped contracting (or produced a non-finite value) after this many corrections.
    Stalled(usize),
}

/// What ends a refinement loop.
#[derive(Clone, Copy)]
enum Stop {
    /// Mixed precision: the componentwise backward error `omega` (see the module docs).
    Componentwise,
    /// Richardson iteration: `|r|_inf <= tol |b|_inf`.
    Relative(f64),
}

/// Denominators `(|A| |x| + |b|)_i` below this count as this in `omega` (so an exactly zero row,
/// `r_i = 0`, contributes 0): below `f64::MIN_POSITIVE / eps` the subnormal spacing exceeds `eps`
/// of the denominator, and a residual there is round-off (LAPACK's `safe2`, without its factor
/// `nz`).
const OMEGA_SAFE_DENOMINATOR: f64 = f64::MIN_POSITIVE / f64::EPSILON;

fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

impl LinearSolver {
    /// `y = A x` for `values` in slot order: for an SPD solver only the lower triangle is read
    /// (`a_ij` with `i > j` stands for both `(i, j)` and `(j, i)`), otherwise the full matrix.
    pub(super) fn mul(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        let lower_only = self.kind == MatrixKind::SymmetricPositiveDefinite;
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            let xj = x[j];
            let mut yj = 0.0;
            for (&i, &a) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if !lower_only {
                    y[i] += a * xj;
                } else if i > j {
                    y[i] += a * xj;
                    yj += a * x[i];
                } else if i == j {
                    yj += a * xj;
                }
            }
            y[j] += yj;
        }
    }

    /// `r = b - A x`; returns `|r|_inf`.
    fn residual(&self, values: &[f64], x: &[f64], b: &[f64], r: &mut [f64]) -> f64 {
        self.mul(values, x, r);
        let mut m = 0.0f64;
        for (ri, &bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
            m = m.max(ri.abs());
        }
        m
    }

    /// `r = b - A x` and `omega = max_i |r_i| / (|A| |x| + |b|)_i` (the componentwise backward
    /// error, zero denominators guarded by [`OMEGA_SAFE_DENOMINATOR`]), in one pass over `A`
    /// (lower triangle only for SPD); `s` is scratch for `|A| |x|`.
    fn residual_componentwise(
        &self,
        values: &[f64],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
        s: &mut [f64],
    ) -> f64 {
        r.fill(0.0);
        s.fill(0.0);
        let lower_only = self.kind == MatrixKind::SymmetricPositiveDefinite;
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            let xj = x[j];
            let (mut rj, mut sj) = (0.0, 0.0);
            for (&i, &a) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if !lower_only {
                    r[i] += a * xj;
                    s[i] += (a * xj).abs();
                } else if i > j {
                    r[i] += a * xj;
                    s[i] += (a * xj).abs();
                    rj += a * x[i];
                    sj += (a * x[i]).abs();
                } else if i == j {
                    rj += a * xj;
                    sj += (a * xj).abs();
                }
            }
            r[j] += rj;
            s[j] += sj;
        }
        let mut omega = 0.0f64;
        for ((ri, &si), &bi) in r.iter_mut().zip(s.iter()).zip(b) {
            *ri = bi - *ri;
            let denominator = (si + bi.abs()).max(OMEGA_SAFE_DENOMINATOR);
            omega = omega.max(ri.abs() / denominator);
        }
        omega
    }

    /// Copies `values` into the mixed state: `f64` in slot order, `f32` in slot order or
    /// gathered straight into the permuted lower triangle.
    pub(super) fn store_mixed_matrix(&mut self, values: &[f64]) {
        let m = self.mixed.as_mut().expect("mixed state");
        m.a.copy_from_slice(values);
        match &m.permuted {
            Some(p) => {
                for (a32, &s) in m.a32.iter_mut().zip(&p.source) {
                    *a32 = values[s] as f32;
                }
            }
            None => {
                for (a32, &v) in m.a32.iter_mut().zip(values) {
                    *a32 = v as f32;
                }
            }
        }
    }

    /// `x <- M^-1 x` with the current factorization (the `f32` factor when the last
    /// `factorize` produced one, otherwise the `f64` factorization).
    pub(super) fn apply_factor(&mut self, x: &mut [f64]) {
        if self.mixed_active {
            let c = self.chol.as_ref().expect("Cholesky state");
            let m = self.mixed.as_mut().expect("mixed state");
            for (w, &v) in m.w.iter_mut().zip(x.iter()) {
                *w = v as f32;
            }
            LltRef::new(&c.symbolic, &m.l32).solve_in_place_with_conj(
                Conj::No,
                MatMut::from_column_major_slice_mut(&mut m.w, self.n, 1),
                Par::Seq,
                MemStack::new(&mut self.mem),
            );
            for (v, &w) in x.iter_mut().zip(m.w.iter()) {
                *v = f64::from(w);
            }
        } else {
            let kind = self.last.expect("factorized");
            self.solve_direct(kind, x);
        }
    }

    /// Preconditioned Richardson iteration `x += M^-1 (b - A x)` from `x = 0` on the matrix
    /// `values`, `b = work.b`, result in `x`, until `stop` (see [`Stop`] and the module docs)
    /// or `max_steps` corrections after the first.
    fn refine(
        &mut self,
        values: &[f64],
        x: &mut [f64],
        stop: Stop,
        max_steps: usize,
    ) -> Refinement {
        let mut work = std::mem::replace(&mut self.work, IterWork::new(0));
        let b_norm = norm_inf(&work.b);
        x.fill(0.0);
        if b_norm == 0.0 {
            self.work = work;
            return Refinement::Converged(0);
        }
        // The error measure of the last iterate: omega, or |r|_inf.
        let mut previous = f64::INFINITY;
        work.r.copy_from_slice(&work.b);
        let mut outcome = Refinement::Stalled(max_steps);
        for k in 0..=max_steps {
            work.z.copy_from_slice(&work.r);
            self.apply_factor(&mut work.z);
            for (xi, &zi) in x.iter_mut().zip(&work.z) {
                *xi += zi;
            }
            let (error, converged, accept_on_stall) = match stop {
                Stop::Componentwise => {
                    let omega =
                        self.residual_componentwise(values, x, &work.b, &mut work.r, &mut work.p);
                    let accept = omega <= MIXED_BACKWARD_ERROR_TOL;
                    (omega, omega <= MIXED_BACKWARD_ERROR_TARGET, accept)
                }
                Stop::Relative(tol) => {
                    let r_norm = self.residual(values, x, &work.b, &mut work.r);
                    (r_norm, r_norm <= tol * b_norm, false)
                }
            };
            if !error.is_finite() {
                outcome = Refinement::Stalled(k);
                break;
            }
            if converged {
                outcome = Refinement::Converged(k);
                break;
            }
            if error > REFINEMENT_CONTRACTION * previous {
                outcome = if accept_on_stall {
                    Refinement::Converged(k)
                } else {
                    Refinement::Stalled(k)
                };
                break;
            }
            previous = error;
        }
        self.work = work;
        outcome
    }

    /// Mixed-precision solve of `A x = rhs` with the `f32` factor; falls back to an `f64`
    /// factorization of the same matrix when refinement stalls.
    pub(super) fn solve_mixed(&mut self, rhs: &mut [f64]) -> Result<(), NewtonError> {
        self.work.b.copy_from_slice(rhs);
        let m = self.mixed.as_mut().expect("mixed state");
        let a = std::mem::take(&mut m.a);
        let outcome = self.refine(&a, rhs, Stop::Componentwise, MAX_REFINEMENT_STEPS);
        let result = match outcome {
            Refinement::Converged(steps) => {
                self.stats.linear_iterations += steps;
                Ok(())
            }
            Refinement::Stalled(steps) => {
                self.stats.linear_iterations += steps;
                self.stats.f64_fallbacks += 1;
                self.mixed_active = false;
                self.last = None;
                let result = self.factorize_double(&a);
                self.record_factorization(&result);
                result.map(|kind| {
                    rhs.copy_from_slice(&self.work.b);
                    self.solve_direct(kind, rhs);
                })
            }
        };
        self.mixed.as_mut().expect("mixed state").a = a;
        result
    }

    /// Solves `A x = rhs` in place for the matrix `values` (slot order; the lower triangle for
    /// SPD) by an iteration preconditioned with the **last factorization**, which may be of
    /// another matrix (an earlier step's) or in `f32`: conjugate gradient for an SPD solver,
    /// Richardson iteration `x += M^-1 (b - A x)` for a general one. Starts from `x = 0`, stops
    /// when `|b - A x|_2 <= tol |b|_2` (CG) or `|b - A x|_inf <= tol |b|_inf` (Richardson).
    /// Returns the iterations (applications of the factor); they are added to
    /// [`LinearSolverStats::linear_iterations`](super::LinearSolverStats::linear_iterations).
    /// Does not allocate.
    ///
    /// Errors: [`NewtonError::NotFactorized`], [`NewtonError::DimensionMismatch`],
    /// [`NewtonError::NonFiniteJacobian`] for a non-finite value, and
    /// [`NewtonError::LinearNotConverged`] when `max_iters` iterations do not reach `tol` or
    /// the iteration breaks down (`rhs` then holds the last iterate).
    pub fn solve_preconditioned(
        &mut self,
        values: &[f64],
        rhs: &mut [f64],
        tol: f64,
        max_iters: usize,
    ) -> Result<usize, NewtonError> {
        let n = self.n;
        if values.len() != self.nnz() {
            return Err(NewtonError::DimensionMismatch {
                what: "matrix values (nnz)",
                expected: self.nnz(),
                found: values.len(),
            });
        }
        if rhs.len() != n {
            return Err(NewtonError::DimensionMismatch {
                what: "right-hand side",
                expected: n,
                found: rhs.len(),
            });
        }
        self.last.ok_or(NewtonError::NotFactorized)?;
        self.check_values(values)?;
        self.work.b.copy_from_slice(rhs);
        let iters = if self.kind == MatrixKind::SymmetricPositiveDefinite {
            self.cg(values, rhs, tol, max_iters)
        } else {
            let stop = Stop::Relative(tol);
            match self.refine(values, rhs, stop, max_iters.saturating_sub(1)) {
                Refinement::Converged(k) => Ok(k + 1),
                Refinement::Stalled(k) => Err(k + 1),
            }
        };
        let (Ok(k) | Err(k)) = iters;
        self.stats.linear_iterations += k;
        match iters {
            Ok(k) => {
                self.stats.solves += 1;
                Ok(k)
            }
            Err(k) => {
                let mut r = std::mem::take(&mut self.work.r);
                let residual = self.residual(values, rhs, &self.work.b, &mut r);
                self.work.r = r;
                Err(NewtonError::LinearNotConverged {
                    iters: k,
                    residual: residual / norm_inf(&self.work.b).max(f64::MIN_POSITIVE),
                })
            }
        }
    }

    /// Preconditioned conjugate gradient (Saad, *Iterative Methods for Sparse Linear Systems*,
    /// alg. 9.1) from `x = 0` for `b = work.b`; `Ok(iterations)` or `Err(iterations)`.
    fn cg(
        &mut self,
        values: &[f64],
        x: &mut [f64],
        tol: f64,
        max_iters: usize,
    ) -> Result<usize, usize> {
        let mut w = std::mem::replace(&mut self.work, IterWork::new(0));
        x.fill(0.0);
        w.r.copy_from_slice(&w.b);
        let b_norm = dot(&w.b, &w.b).sqrt();
        let mut result = Err(max_iters);
        if b_norm == 0.0 {
            result = Ok(0);
        } else {
            w.z.copy_from_slice(&w.r);
            self.apply_factor(&mut w.z);
            w.p.copy_from_slice(&w.z);
            let mut rz = dot(&w.r, &w.z);
            for k in 1..=max_iters {
                self.mul(values, &w.p, &mut w.q);
                let pq = dot(&w.p, &w.q);
                if !(pq > 0.0 && rz.is_finite()) {
                    // Breakdown: the matrix or the preconditioner is not positive definite.
                    result = Err(k);
                    break;
                }
                let alpha = rz / pq;
                for ((xi, ri), (&pi, &qi)) in x.iter_mut().zip(&mut w.r).zip(w.p.iter().zip(&w.q)) {
                    *xi += alpha * pi;
                    *ri -= alpha * qi;
                }
                if dot(&w.r, &w.r).sqrt() <= tol * b_norm {
                    result = Ok(k);
                    break;
                }
                w.z.copy_from_slice(&w.r);
                self.apply_factor(&mut w.z);
                let rz_new = dot(&w.r, &w.z);
                let beta = rz_new / rz;
                rz = rz_new;
                for (pi, &zi) in w.p.iter_mut().zip(&w.z) {
                    *pi = zi + beta * *pi;
                }
            }
        }
        self.work = w;
        result
    }

    /// `f32` Cholesky of the matrix stored by `store_mixed_matrix`; false if it is not
    /// positive definite in `f32` or the factor is not finite.
    pub(super) fn try_llt_f32(&mut self) -> bool {
        let kind_ok = self.kind == MatrixKind::SymmetricPositiveDefinite;
        debug_assert!(kind_ok);
        let c = self.chol.as_ref().expect("Cholesky state");
        let m = self.mixed.as_mut().expect("mixed state");
        let stack = MemStack::new(&mut self.mem);
        let ok = match (c.symbolic.raw(), &m.permuted) {
            (SymbolicCholeskyRaw::Supernodal(sn), Some(p)) => {
                let pattern = super::square_pattern(self.n, &p.col_ptr, &p.row_idx);
                supernodal::factorize_supernodal_numeric_llt::<usize, f32>(
                    &mut m.l32,
                    SparseColMatRef::new(pattern, &m.a32[..]),
                    Default::default(),
                    sn,
                    self.par,
                    stack,
                    Default::default(),
                )
                .is_ok()
            }
            _ => c
                .symbolic
                .factorize_numeric_llt::<f32>(
                    &mut m.l32,
                    SparseColMatRef::new(
                        super::square_pattern(self.n, &self.col_ptr, &self.row_idx),
                        &m.a32[..],
                    ),
                    faer::Side::Lower,
                    Default::default(),
                    self.par,
                    stack,
                    Default::default(),
                )
                .is_ok(),
        };
        let ok = ok && m.l32.iter().all(|v| v.is_finite());
        if ok {
            self.stats.last_factor_flops = c.flops;
        }
        ok
    }
}
