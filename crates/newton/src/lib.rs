//! Newton-Raphson for nonlinear systems `r(u) = 0` with a fixed-pattern sparse Jacobian.
//!
//! The crate knows nothing about particles or physics: a problem implements
//! [`NonlinearProblem`] (dimension, a [`SparsePattern`] declared once, residual, Jacobian values in
//! slot order, optionally a merit function), and [`NewtonSolver`] drives a damped Newton iteration
//! with a backtracking Armijo line search. Linear systems are solved by [`LinearSolver`]: faer's
//! sparse Cholesky (`LL^T`, falling back to `LDL^T` then LU for indefinite symmetric matrices) or
//! LU (simplicial or supernodal) for general matrices, with the symbolic analysis done once and
//! numeric factorizations and solves that do not allocate after warm-up (except a constant number
//! of small allocations per supernodal LU factorization, made inside faer).
//!
//! See `docs/newton.md` in the workspace for the algorithm, tolerances and fallback order.
#![warn(missing_docs)]

mod error;
mod line_search;
mod linear;
mod newton;
mod options;
mod pattern;
mod problem;
mod report;
mod reuse;
mod shift;

pub use error::NewtonError;
pub use linear::{
    nested_dissection, FactorPrecision, FactorizationKind, LinearSolver, LinearSolverStats,
    MatrixKind, Ordering, LDLT_PIVOT_TOL, LU_PIVOT_TOL_PER_DIM, MAX_REFINEMENT_STEPS,
    MIXED_BACKWARD_ERROR_TARGET, MIXED_BACKWARD_ERROR_TOL, MIXED_MIN_FLOPS, ND_LEAF,
    REFINEMENT_CONTRACTION,
};
pub use newton::NewtonSolver;
pub use options::{NewtonOptions, NONMONOTONE_MAX_MEMORY, STALL_RATE};
pub use pattern::SparsePattern;
pub use problem::NonlinearProblem;
pub use report::{NewtonObserver, NewtonReport, NewtonState, NoObserver, Termination};
pub use reuse::{JacobianReuse, MAX_CONTRACTION_RATE, MAX_FACTORIZATION_AGE};
pub use shift::{SHIFT_INITIAL, SHIFT_LOWER, SHIFT_MAX, SHIFT_MIN, SHIFT_RAISE};

/// The README example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
