//! Error type shared by the pattern, the linear solver and the Newton solver.

/// Everything that can go wrong in this crate; every variant carries the numbers needed to act on it.
///
/// No variant owns heap data, so building an error on the hot path does not allocate.
#[derive(thiserror::Error, Debug, Clone, PartialEq)]
pub enum NewtonError {
    /// The iteration limit was reached (or the step stagnated) before the residual met the tolerances.
    #[error("Newton did not converge in {iters} iterations (residual {residual:e})")]
    NotConverged {
        /// Newton iterations performed.
        iters: usize,
        /// Residual 2-norm at the last (finite) iterate.
        residual: f64,
    },
    /// The residual grew beyond `divergence_factor * |r0|`.
    #[error("Newton diverged after {iters} iterations (residual {residual:e})")]
    Diverged {
        /// Newton iterations performed.
        iters: usize,
        /// Residual 2-norm at the last (finite) iterate.
        residual: f64,
    },
    /// The Jacobian could not be factorized (zero/tiny pivot) or the linear solve produced non-finite values.
    #[error("singular Jacobian at Newton iteration {iter} (column/pivot {index}): {detail}")]
    SingularJacobian {
        /// Newton iteration (1-based; 0 when raised by a bare `LinearSolver`).
        iter: usize,
        /// Pivot (elimination step) or column index where the failure was detected.
        index: usize,
        /// Static description of the failure.
        detail: &'static str,
    },
    /// A Jacobian value was NaN or infinite.
    #[error("non-finite Jacobian value at Newton iteration {iter}")]
    NonFiniteJacobian {
        /// Newton iteration (1-based; 0 when raised by a bare `LinearSolver`).
        iter: usize,
    },
    /// The residual at the initial guess (iteration 0) or at every trial step was NaN or infinite.
    #[error("non-finite residual at Newton iteration {iter}")]
    NonFiniteResidual {
        /// Newton iteration (0 = initial guess).
        iter: usize,
    },
    /// A slice had the wrong length.
    #[error("dimension mismatch for {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which quantity had the wrong length.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A pattern entry lies outside the `dim x dim` matrix.
    #[error("pattern entry ({row}, {col}) out of range for dimension {dim}")]
    IndexOutOfRange {
        /// Row index of the offending entry.
        row: usize,
        /// Column index of the offending entry.
        col: usize,
        /// Matrix dimension.
        dim: usize,
    },
    /// The pattern has dimension 0 or no entries.
    #[error("empty sparsity pattern")]
    EmptyPattern,
    /// A `SymmetricPositiveDefinite` pattern lacks the transpose `(col, row)` of entry `(row, col)`.
    #[error(
        "pattern is not structurally symmetric: ({row}, {col}) present, ({col}, {row}) missing"
    )]
    PatternNotSymmetric {
        /// Row of the entry whose transpose is missing.
        row: usize,
        /// Column of the entry whose transpose is missing.
        col: usize,
    },
    /// `solve_in_place` was called before a successful `factorize`.
    #[error("linear solve requested before a successful factorization")]
    NotFactorized,
    /// An iterative linear solve (`LinearSolver::solve_preconditioned`) did not reach its tolerance.
    #[error("preconditioned linear solve did not converge in {iters} iterations (relative residual {residual:e})")]
    LinearNotConverged {
        /// Iterations (applications of the factor) performed.
        iters: usize,
        /// `|b - A x|_inf / |b|_inf` at the last iterate.
        residual: f64,
    },
    /// A custom or nested-dissection ordering was not usable.
    #[error("invalid ordering at entry {index}: {detail}")]
    InvalidOrdering {
        /// Entry of the permutation or coordinate list at fault.
        index: usize,
        /// Static description of the fault.
        detail: &'static str,
    },
    /// Compressed-column arrays given to [`crate::SparsePattern::from_csc`] are not a valid pattern.
    #[error("invalid compressed-column pattern at column {col}: {detail}")]
    InvalidPattern {
        /// Column at fault.
        col: usize,
        /// Static description of the fault.
        detail: &'static str,
    },
    /// faer's symbolic analysis failed (out of memory or index overflow).
    #[error("symbolic analysis failed: {detail}")]
    SymbolicAnalysis {
        /// Static description of the failure.
        detail: &'static str,
    },
}

impl NewtonError {
    /// Returns the error with its Newton iteration number replaced (for errors raised by the linear solver).
    pub(crate) fn at_iter(self, k: usize) -> Self {
        match self {
            NewtonError::SingularJacobian { index, detail, .. } => NewtonError::SingularJacobian {
                iter: k,
                index,
                detail,
            },
            NewtonError::NonFiniteJacobian { .. } => NewtonError::NonFiniteJacobian { iter: k },
            other => other,
        }
    }

    /// `DimensionMismatch { what, expected, found }` unless `found == expected`.
    pub(crate) fn check_len(
        what: &'static str,
        expected: usize,
        found: usize,
    ) -> Result<(), NewtonError> {
        if found == expected {
            Ok(())
        } else {
            Err(NewtonError::DimensionMismatch {
                what,
                expected,
                found,
            })
        }
    }
}
