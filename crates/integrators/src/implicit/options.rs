//! The options of the Newton-based implicit methods (backward Euler, implicit midpoint,
//! BDF2): Newton settings, the linear-solver choice, the tangent, the retries.
use super::TangentMode;
use timestep_newton::{FactorPrecision, JacobianReuse, NewtonOptions};

/// Newton settings the implicit methods use unless told otherwise: residual in N s
/// (momentum), absolute 1e-11, relative 1e-8, at least one and up to 25 iterations with
/// line search (the one iteration makes linear problems exact however small the state), and
/// a stall stop after 5 iterations in a row that each remove under 10% of the residual: the
/// step is then halved at once instead of after 25 iterations (cloth-32 from rest: 509 to 428
/// factorizations in 60 steps, docs/newton.md), and a nonmonotone line search of memory 4
/// (Grippo et al. 1986), which lets `|r|` rise for a few iterations in the folds of a falling
/// cloth instead of crawling (cloth-32 from rest: 428 to 385 factorizations, cloth-64 over 60
/// steps 1742 to 1307, docs/newton.md); implicit midpoint keeps the monotone search
/// ([`ImplicitOptions::midpoint`]).
pub fn implicit_newton_options() -> NewtonOptions {
    NewtonOptions {
        abs_tol: 1e-11,
        rel_tol: 1e-8,
        step_tol: 1e-13,
        max_iters: 25,
        min_iters: 1,
        stall_iters: 5,
        nonmonotone_memory: 4,
        ..NewtonOptions::default()
    }
}

/// How the Newton iterations of an implicit step get their linear solves (`--linear-solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LinearSolverChoice {
    /// Full Newton: a fresh `f64` factorization at every Newton iteration.
    FullNewton,
    /// Modified Newton: one `f64` factorization per step, kept across its iterations and
    /// refreshed by the rule of `docs/newton.md` (`--linear-solver direct`).
    #[default]
    Direct,
    /// Modified Newton like `Direct` with an `f32` Cholesky factor refined in `f64` to the same
    /// residual (`FactorPrecision::Mixed`, `f64` fallback counted) (`--linear-solver mixed`).
    Mixed,
    /// Modified Newton whose factorization is also kept across steps, refreshed by the same
    /// rule, after [`timestep_newton::MAX_FACTORIZATION_AGE`] steps, or when the step's matrix
    /// coefficients change by more than [`MAX_COEFFICIENT_CHANGE`] (`--linear-solver lagged`).
    Lagged,
}

impl LinearSolverChoice {
    /// The Newton solver's reuse setting for this choice.
    pub fn reuse(self) -> JacobianReuse {
        match self {
            Self::FullNewton => JacobianReuse::Never,
            Self::Direct | Self::Mixed => JacobianReuse::WithinSolve,
            Self::Lagged => JacobianReuse::AcrossSolves,
        }
    }

    /// The factorization precision for this choice.
    pub fn precision(self) -> FactorPrecision {
        match self {
            Self::Mixed => FactorPrecision::Mixed,
            _ => FactorPrecision::Double,
        }
    }
}

/// A lagged factorization is refreshed when a coefficient of the step matrix
/// `M - a c dF/dv - a b dF/dx` changes by more than this fraction (CVODE's `DGMAX = 0.3` on
/// `|gamma / gamma_prev - 1|`).
pub const MAX_COEFFICIENT_CHANGE: f64 = 0.3;

/// Options shared by the Newton-based implicit methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImplicitOptions {
    /// Newton settings (see [`implicit_newton_options`]); its `reuse` is set from `linear_solver`.
    pub newton: NewtonOptions,
    /// How the linear systems are solved and their factorizations reused; default
    /// [`LinearSolverChoice::Direct`] (modified Newton).
    pub linear_solver: LinearSolverChoice,
    /// How many times a failed step may be halved (depth of the half-step retries); default 6.
    pub max_halvings: u32,
    /// Which tangent Newton uses. Default [`TangentMode::Symmetric`]: the symmetric part of
    /// the exact tangent, so Cholesky applies (falling back to LDL^T or LU when compressed
    /// springs make it indefinite); it equals the exact tangent unless spring damping is
    /// present. `Exact` converges quadratically but needs LU with spring damping (about 4x
    /// slower per step on cloth-32, see docs/benchmarks.md).
    pub tangent: TangentMode,
    /// Use the incremental potential as the line-search merit when every force is variational
    /// (default true); otherwise, and when false, `|r|^2 / 2`.
    pub energy_merit: bool,
    /// Threads for the Cholesky factorizations (faer's `Par::rayon`): the same bits for any
    /// count. Default 1 (sequential; more threads allocate per factorization in faer's
    /// kernels). Without the crate's `parallel` feature every count means one.
    pub threads: usize,
}

impl ImplicitOptions {
    /// The defaults of implicit midpoint: as [`ImplicitOptions::default`] with the monotone
    /// line search (`nonmonotone_memory = 1`): the nonmonotone one, which wins for backward
    /// Euler and BDF2, did not on implicit midpoint (cloth-32 from rest, 120 steps at 1/120 s:
    /// 6205 against 5206 factorizations; cloth-64, 40 steps: 544 against 552; docs/newton.md).
    pub fn midpoint() -> Self {
        let defaults = Self::default();
        Self {
            newton: NewtonOptions {
                nonmonotone_memory: 1,
                ..defaults.newton
            },
            ..defaults
        }
    }
}

impl Default for ImplicitOptions {
    fn default() -> Self {
        Self {
            newton: implicit_newton_options(),
            linear_solver: LinearSolverChoice::default(),
            max_halvings: 6,
            tangent: TangentMode::Symmetric,
            energy_merit: true,
            threads: 1,
        }
    }
}
