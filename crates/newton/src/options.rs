//! The Newton solver's settings.

use crate::JacobianReuse;

/// An iteration is slow when `|r_k| > STALL_RATE |r_{k-1}|` (it removes under 10% of the
/// residual); [`NewtonOptions::stall_iters`](crate::NewtonOptions::stall_iters) consecutive slow iterations stop the solve.
pub const STALL_RATE: f64 = 0.9;

/// Longest memory of the nonmonotone line search ([`NewtonOptions::nonmonotone_memory`](crate::NewtonOptions::nonmonotone_memory) is
/// clamped to `1..=NONMONOTONE_MAX_MEMORY`; the recent merits live in a fixed array).
pub const NONMONOTONE_MAX_MEMORY: usize = 16;

/// Newton solver settings. Norms are Euclidean 2-norms over all unknowns, in the problem's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Absolute residual tolerance: converged when `|r|_2 <= abs_tol`. Units of `r`; `>= 0`; default `1e-10`.
    pub abs_tol: f64,
    /// Relative residual tolerance: converged when `|r|_2 <= rel_tol * |r0|_2`. Dimensionless, `[0, 1)`; default `1e-10`.
    pub rel_tol: f64,
    /// Step tolerance: stop with `StepTolerance` when a full Newton step has `|du|_2 <= step_tol * (1 + |u|_2)`. Dimensionless; `>= 0`; default `1e-12`.
    pub step_tol: f64,
    /// Maximum Newton iterations (accepted updates of `u`); default `20`.
    pub max_iters: usize,
    /// Enable the backtracking Armijo line search; when `false` full steps are taken (only non-finite trials are cut). Default `true`.
    pub line_search: bool,
    /// Armijo sufficient-decrease constant `c1` in `(0, 1)`; larger demands more decrease. Default `1e-4`.
    pub armijo_c1: f64,
    /// Maximum step halvings per iteration; after that the smallest step is taken anyway. Default `10`.
    pub max_backtracks: usize,
    /// Divergence guard: stop with `Diverged` when `|r| > divergence_factor * |r0|`. Dimensionless, `> 1`; default `1e8`.
    pub divergence_factor: f64,
    /// Iterations always performed before the residual tests can stop the solve (0 or 1 in
    /// practice). 1 makes a linear problem solved exactly even when `|r0| <= abs_tol`,
    /// which matters when the unknowns are tiny compared with `abs_tol`. Default `0`.
    pub min_iters: usize,
    /// Whether a factorization is kept across iterations (modified Newton) or solves (lagged);
    /// default [`JacobianReuse::Never`] (full Newton). Refresh rule: `docs/newton.md`.
    pub reuse: JacobianReuse,
    /// Stop with [`Termination::Stalled`](crate::Termination::Stalled) (a `NotConverged` error) after this many consecutive
    /// iterations each slower than [`STALL_RATE`], so a caller that can cut the step does so
    /// early instead of at `max_iters`; 0 (default) never stops for that.
    pub stall_iters: usize,
    /// Levenberg-Marquardt shift for indefinite Hessians: when the problem has a custom merit
    /// (`r = grad merit`), factorize `J + mu D` with `mu` raised while the direction is not a
    /// descent direction or the line search cuts, lowered after full steps (rule and constants:
    /// `docs/newton.md`, "Levenberg-Marquardt shift"). Default `false` (plain Newton).
    pub hessian_shift: bool,
    /// Memory `M` of the nonmonotone line search on the default merit `0.5 |r|^2` (Grippo,
    /// Lampariello & Lucidi 1986): a trial is accepted when its merit is below the **largest**
    /// merit of the last `M` Newton iterates (the current one included, the initial guess not) plus the Armijo term, so the
    /// residual may rise for a while. `1` (default) is the monotone Armijo search; clamped to
    /// `1..=`[`NONMONOTONE_MAX_MEMORY`]; backward Euler and BDF2 use 4 (`docs/newton.md`).
    pub nonmonotone_memory: usize,
}

impl Default for NewtonOptions {
    /// `abs_tol 1e-10, rel_tol 1e-10, step_tol 1e-12, max_iters 20, line_search true, armijo_c1 1e-4, max_backtracks 10, divergence_factor 1e8, min_iters 0, reuse Never, stall_iters 0, hessian_shift false, nonmonotone_memory 1`.
    fn default() -> Self {
        Self {
            abs_tol: 1e-10,
            rel_tol: 1e-10,
            step_tol: 1e-12,
            max_iters: 20,
            line_search: true,
            armijo_c1: 1e-4,
            max_backtracks: 10,
            divergence_factor: 1e8,
            min_iters: 0,
            reuse: JacobianReuse::Never,
            stall_iters: 0,
            hessian_shift: false,
            nonmonotone_memory: 1,
        }
    }
}
