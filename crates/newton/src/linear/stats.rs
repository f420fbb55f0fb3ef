//! The counters a linear solver keeps over its lifetime.

/// Counters kept by a [`LinearSolver`](super::LinearSolver) over its lifetime.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinearSolverStats {
    /// Symbolic analyses performed (Cholesky at set-up for SPD, LU at set-up for General or at the first fallback).
    pub symbolic_analyses: usize,
    /// Successful numeric factorizations (`factorize` calls returning `Ok`).
    pub factorizations: usize,
    /// `factorize` calls that returned an error.
    pub failed_factorizations: usize,
    /// Cholesky `LL^T` attempts that failed (matrix not positive definite) and fell back.
    pub llt_failures: usize,
    /// `LDL^T` attempts that failed (zero or tiny pivot) and fell back to LU.
    pub ldlt_failures: usize,
    /// Successful factorizations that ended in LU (General kind or SPD fallback).
    pub lu_factorizations: usize,
    /// Successful `solve_in_place` calls.
    pub solves: usize,
    /// Flop estimate of the last successful numeric factorization (see [`LinearSolver::factor_flops`](super::LinearSolver::factor_flops)).
    pub last_factor_flops: f64,
    /// Successful `f32` factorizations (mixed precision).
    pub mixed_factorizations: usize,
    /// Iterations beyond direct solves: refinement corrections after the first `f32` solve of a
    /// mixed solve, plus every factor application of [`LinearSolver::solve_preconditioned`](super::LinearSolver::solve_preconditioned).
    pub linear_iterations: usize,
    /// Mixed-precision factorizations or solves that fell back to an `f64` factorization
    /// (`f32` `LL^T` failed, or refinement stalled).
    pub f64_fallbacks: usize,
}
