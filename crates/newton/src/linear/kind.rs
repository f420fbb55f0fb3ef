//! What a linear solver is asked for and what it did: the matrix kind, the factorization
//! used, the precision of the factor.

/// Which factorization a matrix gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MatrixKind {
    /// Symmetric (full pattern and full values stored): try Cholesky `LL^T`, fall back to `LDL^T`, then LU.
    SymmetricPositiveDefinite,
    /// General square matrix: sparse LU with partial pivoting.
    General,
}

/// Which factorization was actually used for the last `factorize()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FactorizationKind {
    /// Cholesky `A = L L^T` (fill-reducing AMD ordering).
    Llt,
    /// `A = L D L^T` without pivoting or regularization, on the Cholesky symbolic structure.
    Ldlt,
    /// `P A Q = L U` with COLAMD column ordering and partial (row) pivoting.
    Lu,
}

/// Precision of the numeric factorization ([`LinearSolver::set_precision`](super::LinearSolver::set_precision)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FactorPrecision {
    /// `f64` factorization and a direct solve (the default).
    #[default]
    Double,
    /// `f32` Cholesky factor plus `f64` iterative refinement against the `f64` matrix until the
    /// componentwise backward error is that of an `f64` solve ([`MIXED_BACKWARD_ERROR_TARGET`](super::MIXED_BACKWARD_ERROR_TARGET),
    /// or [`MIXED_BACKWARD_ERROR_TOL`](super::MIXED_BACKWARD_ERROR_TOL) where refinement stops contracting); an `f64` factorization (counted in
    /// [`LinearSolverStats::f64_fallbacks`](super::LinearSolverStats::f64_fallbacks)) when the `f32` `LL^T` fails or refinement stalls.
    /// Only for [`MatrixKind::SymmetricPositiveDefinite`]; a general solver ignores it.
    Mixed,
    /// `Mixed` when the symbolic Cholesky's flop count is at least [`MIXED_MIN_FLOPS`],
    /// `Double` below (where the refinement steps cost more than the `f32` factorization
    /// saves); resolved by [`LinearSolver::set_precision`](super::LinearSolver::set_precision), which
    /// [`LinearSolver::precision`](super::LinearSolver::precision)
    /// then reports.
    Auto,
}

/// Smallest Cholesky flop count at which [`FactorPrecision::Auto`] takes mixed precision.
/// Measured per linearized-backward-Euler step (docs/history/benchmarks-2026-12.md, "Mixed
/// precision at equal accuracy"): mixed / `f64` was 1.04-1.14 on cloth-16 (3.8e6 flops), about
/// 1 on cloth-32 (5.0e7) and 0.95 on cloth-64 (4.3e8); the threshold sits between cloth-32
/// and cloth-64.
pub const MIXED_MIN_FLOPS: f64 = 1e8;
