//! What a nonlinear system gives the Newton solver.

use crate::{MatrixKind, SparsePattern};

/// A nonlinear system `r(u) = 0` with a fixed-pattern sparse Jacobian `J = dr/du`.
pub trait NonlinearProblem {
    /// Number of unknowns (and of residual components).
    fn dim(&self) -> usize;
    /// The fixed sparsity pattern of `J`, declared once (full symmetric pattern for SPD kinds).
    fn jacobian_pattern(&self) -> &SparsePattern;
    /// Which factorization the Jacobian gets.
    fn matrix_kind(&self) -> MatrixKind;
    /// Writes `r(u)` into `r` (length `dim`).
    fn residual(&mut self, u: &[f64], r: &mut [f64]);
    /// Writes `J(u)` values in the pattern's slot order (`values` has length nnz; the solver zeroes it first).
    fn jacobian(&mut self, u: &[f64], values: &mut [f64]);
    /// Optional merit function for the line search (e.g. an incremental potential whose gradient is `r`); `None` => `0.5 |r|^2`.
    ///
    /// `r` is the residual already evaluated at `u`.
    fn merit(&mut self, _u: &[f64], _r: &[f64]) -> Option<f64> {
        None
    }
    /// Optional positive diagonal metric `D` of the Levenberg-Marquardt shift `J + mu D`
    /// ([`NewtonOptions::hessian_shift`](crate::NewtonOptions::hessian_shift)), e.g. the mass matrix; `false` (default) => `|diag J|`
    /// (Marquardt's scaling).
    fn shift_metric(&mut self, _d: &mut [f64]) -> bool {
        false
    }
}
