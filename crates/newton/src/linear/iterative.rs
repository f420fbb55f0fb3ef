//! Iterations on top of a factorization `M`: preconditioned Richardson iteration
//! `x_{k+1} = x_k + M^-1 (b - A x_k)` (the iterative refinement of mixed precision, and a factor
//! used on another matrix, e.g. the previous step's) and preconditioned conjugate gradient.
//! The factor is any `apply(x)` that computes `x <- M^-1 x`.

use super::csc::CscPattern;
use super::mixed_refinement::{MIXED_BACKWARD_ERROR_TARGET, MIXED_BACKWARD_ERROR_TOL};

/// A refinement step must multiply the backward error (`omega` for mixed precision, `|r|_inf`
/// for Richardson) by at most this, or the iteration has stopped contracting (the contraction
/// factor is about `cond(A) eps_f32`, so 0.5 means `cond(A)` near `1e7`).
pub const REFINEMENT_CONTRACTION: f64 = 0.5;

/// `n`-vectors of the iterative solves, allocated with the solver.
pub(super) struct IterWork {
    /// Copy of the right-hand side.
    pub(super) b: Vec<f64>,
    /// Residual.
    pub(super) r: Vec<f64>,
    /// Preconditioned residual / correction.
    z: Vec<f64>,
    /// CG search direction; `|A| |x| + |b|` of the componentwise stop.
    p: Vec<f64>,
    /// `A p`.
    q: Vec<f64>,
}

impl IterWork {
    /// Five zero vectors of length `n`.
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
pub(super) enum Refinement {
    /// Met the tolerance after this many corrections beyond the first solve.
    Converged(usize),
    /// Stopped contracting (or produced a non-finite value) after this many corrections.
    Stalled(usize),
}

/// What ends a refinement loop.
#[derive(Clone, Copy)]
pub(super) enum Stop {
    /// Mixed precision: the componentwise backward error `omega` (see `mixed_refinement`).
    Componentwise,
    /// Richardson iteration: `|r|_inf <= tol |b|_inf`.
    Relative(f64),
}

/// `|x|_inf`.
pub(super) fn norm_inf(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// Preconditioned Richardson iteration `x += M^-1 (b - A x)` from `x = 0` on the matrix
/// `values` (slot order of `pattern`), `b = work.b`, result in `x`, until `stop` or `max_steps`
/// corrections after the first; `apply` computes `x <- M^-1 x`.
pub(super) fn refine(
    pattern: &CscPattern,
    values: &[f64],
    work: &mut IterWork,
    x: &mut [f64],
    (stop, max_steps): (Stop, usize),
    mut apply: impl FnMut(&mut [f64]),
) -> Refinement {
    let b_norm = norm_inf(&work.b);
    x.fill(0.0);
    if b_norm == 0.0 {
        return Refinement::Converged(0);
    }
    // The error measure of the last iterate: omega, or |r|_inf.
    let mut previous = f64::INFINITY;
    work.r.copy_from_slice(&work.b);
    for k in 0..=max_steps {
        work.z.copy_from_slice(&work.r);
        apply(&mut work.z);
        for (xi, &zi) in x.iter_mut().zip(&work.z) {
            *xi += zi;
        }
        let (error, converged, accept_on_stall) = match stop {
            Stop::Componentwise => {
                let omega =
                    pattern.residual_componentwise(values, x, &work.b, &mut work.r, &mut work.p);
                let accept = omega <= MIXED_BACKWARD_ERROR_TOL;
                (omega, omega <= MIXED_BACKWARD_ERROR_TARGET, accept)
            }
            Stop::Relative(tol) => {
                let r_norm = pattern.residual(values, x, &work.b, &mut work.r);
                (r_norm, r_norm <= tol * b_norm, false)
            }
        };
        if !error.is_finite() {
            return Refinement::Stalled(k);
        }
        if converged {
            return Refinement::Converged(k);
        }
        if error > REFINEMENT_CONTRACTION * previous {
            return if accept_on_stall {
                Refinement::Converged(k)
            } else {
                Refinement::Stalled(k)
            };
        }
        previous = error;
    }
    Refinement::Stalled(max_steps)
}

/// Preconditioned conjugate gradient (Saad, *Iterative Methods for Sparse Linear Systems*,
/// alg. 9.1) from `x = 0` for `b = work.b` on the matrix `values` until
/// `|b - A x|_2 <= tol |b|_2`; `Ok(iterations)` or `Err(iterations)` (not converged in
/// `max_iters`, or a breakdown); `apply` computes `x <- M^-1 x`.
pub(super) fn cg(
    pattern: &CscPattern,
    values: &[f64],
    w: &mut IterWork,
    x: &mut [f64],
    (tol, max_iters): (f64, usize),
    mut apply: impl FnMut(&mut [f64]),
) -> Result<usize, usize> {
    x.fill(0.0);
    w.r.copy_from_slice(&w.b);
    let b_norm = dot(&w.b, &w.b).sqrt();
    if b_norm == 0.0 {
        return Ok(0);
    }
    w.z.copy_from_slice(&w.r);
    apply(&mut w.z);
    w.p.copy_from_slice(&w.z);
    let mut rz = dot(&w.r, &w.z);
    for k in 1..=max_iters {
        pattern.mul(values, &w.p, &mut w.q);
        let pq = dot(&w.p, &w.q);
        if !(pq > 0.0 && rz.is_finite()) {
            // Breakdown: the matrix or the preconditioner is not positive definite.
            return Err(k);
        }
        let alpha = rz / pq;
        for ((xi, ri), (&pi, &qi)) in x.iter_mut().zip(&mut w.r).zip(w.p.iter().zip(&w.q)) {
            *xi += alpha * pi;
            *ri -= alpha * qi;
        }
        if dot(&w.r, &w.r).sqrt() <= tol * b_norm {
            return Ok(k);
        }
        w.z.copy_from_slice(&w.r);
        apply(&mut w.z);
        let rz_new = dot(&w.r, &w.z);
        let beta = rz_new / rz;
        rz = rz_new;
        for (pi, &zi) in w.p.iter_mut().zip(&w.z) {
            *pi = zi + beta * *pi;
        }
    }
    Err(max_iters)
}

/// The iteration of `solve_preconditioned`: CG for an SPD pattern (`pattern.lower_only`),
/// Richardson for a general one, `limits = (tol, max_iters)` with `max_iters` counting every
/// application of the factor; `Ok(iterations)` or `Err(iterations)`.
pub(super) fn preconditioned(
    pattern: &CscPattern,
    values: &[f64],
    work: &mut IterWork,
    x: &mut [f64],
    (tol, max_iters): (f64, usize),
    apply: impl FnMut(&mut [f64]),
) -> Result<usize, usize> {
    if pattern.lower_only {
        cg(pattern, values, work, x, (tol, max_iters), apply)
    } else {
        let stop = (Stop::Relative(tol), max_iters.saturating_sub(1));
        match refine(pattern, values, work, x, stop, apply) {
            Refinement::Converged(k) => Ok(k + 1),
            Refinement::Stalled(k) => Err(k + 1),
        }
    }
}
