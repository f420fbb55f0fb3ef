//! Linearized backward Euler (Baraff & Witkin 1998): one linear solve per step.
use super::assembly::TangentAssembler;
use super::retry::{ImplicitAttempt, Retries};
use super::{matrix_kind, TangentMode};
use crate::{
    EvalStats, Integrator, IntegratorError, LinearSolverChoice, MethodInfo, MethodKind, StepError,
    StepReport, Stepper,
};
use timestep_model::{ModelError, State, System};
use timestep_newton::{FactorPrecision, LinearSolver, MatrixKind, NewtonError};

/// `(M - dt D - dt^2 K) dv = dt (F + dt K v)` with `F, K = dF/dx, D = dF/dv` at `(x, v)`,
/// then `v' = v + dv`, `x' = x + dt v'` (Baraff & Witkin 1998, eq. 18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizedBackwardEuler {
    /// Which tangent `K`, `D` the step uses (matrix and `K v`). Default
    /// [`TangentMode::Definite`]: compressed springs lose their transverse stiffness and spring
    /// damping its asymmetric `dF/dx` term (Baraff & Witkin drop it too), so `M - dt D - dt^2 K`
    /// stays positive definite. With the exact or merely symmetrized tangent a near-singular
    /// indefinite matrix amplifies buckling modes: cloth-32 and cloth-64 blow up at dt = 1/60 s
    /// (docs/methods.md).
    pub tangent: TangentMode,
    /// How many times a step whose linear solve fails may be halved; default 6.
    pub max_halvings: u32,
    /// Precision of the factorization (`docs/newton.md`); default `Auto`: `Mixed` (an `f32`
    /// Cholesky factor refined in `f64` to the componentwise backward error of the `f64` solve,
    /// `f64` fallback counted in `factorizations`) from `MIXED_MIN_FLOPS` factorization flops
    /// on (cloth-64: 0.95x the time of `Double` per step), `Double` below (cloth-16: mixed was
    /// 1.04-1.14x); docs/benchmarks.md. `Double` factors and solves in `f64`.
    pub precision: FactorPrecision,
    /// Threads for the Cholesky factorization's dense kernels; default 1. Results are
    /// bit-identical for any count.
    pub threads: usize,
    /// Reuse the factorization across steps; default false (a fresh factorization every
    /// step). When true a step first solves by conjugate gradient preconditioned by the last
    /// factorization (an earlier step's) to a relative residual of [`LAGGED_CG_TOLERANCE`],
    /// and factorizes its own matrix only when [`LAGGED_MAX_CG_ITERATIONS`] do not suffice
    /// (docs/newton.md, "Lagged factorizations in linearized backward Euler").
    pub lagged: bool,
}

/// Relative residual `|b - A x|_2 / |b|_2` a lagged linearized backward Euler step solves to.
pub const LAGGED_CG_TOLERANCE: f64 = 1e-10;

/// Conjugate-gradient iterations a lagged step tries before it factorizes its own matrix.
pub const LAGGED_MAX_CG_ITERATIONS: usize = 12;

/// Largest back-off exponent of lagged steps: after failures, at most `2^5 - 1 = 31` attempts
/// in a row factorize without trying CG.
pub const LAGGED_MAX_BACKOFF: u32 = 5;

impl Default for LinearizedBackwardEuler {
    fn default() -> Self {
        Self {
            tangent: TangentMode::Definite,
            max_halvings: 6,
            precision: FactorPrecision::Auto,
            threads: 1,
            lagged: false,
        }
    }
}

impl LinearizedBackwardEuler {
    /// This method with a `--linear-solver` choice: `Direct` factors in `f64` every step,
    /// `Mixed` in `f32` refined in `f64` every step, `Lagged` keeps the factorization across
    /// steps (precision unchanged); `None` for `FullNewton` (one linear solve per step: there is
    /// no Newton iteration to choose for).
    pub fn with_linear_solver(self, choice: LinearSolverChoice) -> Option<Self> {
        match choice {
            LinearSolverChoice::FullNewton => None,
            LinearSolverChoice::Direct => Some(Self {
                precision: FactorPrecision::Double,
                lagged: false,
                ..self
            }),
            LinearSolverChoice::Mixed => Some(Self {
                precision: FactorPrecision::Mixed,
                lagged: false,
                ..self
            }),
            LinearSolverChoice::Lagged => Some(Self {
                lagged: true,
                ..self
            }),
        }
    }
}

impl Integrator for LinearizedBackwardEuler {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: "linearized-backward-euler",
            order: 1,
            kind: MethodKind::Implicit,
            description: "Baraff-Witkin: one linear solve per step with F, K, D at (x, v); order 1",
            first_order_form: false,
        }
    }

    fn tangent(&self) -> Option<TangentMode> {
        Some(self.tangent)
    }

    /// `Lagged` when lagged, else `Direct` / `Mixed` for a fixed precision; `None` for the
    /// default `Auto` precision, which is none of the `--linear-solver` choices.
    fn linear_solver(&self) -> Option<LinearSolverChoice> {
        match (self.lagged, self.precision) {
            (true, _) => Some(LinearSolverChoice::Lagged),
            (false, FactorPrecision::Double) => Some(LinearSolverChoice::Direct),
            (false, FactorPrecision::Mixed) => Some(LinearSolverChoice::Mixed),
            (false, FactorPrecision::Auto) => None,
        }
    }

    fn threads(&self) -> Option<usize> {
        Some(self.threads)
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        if system.particles().free_count() == 0 {
            return Err(ModelError::AllPinned {
                count: system.particle_count(),
            }
            .into());
        }
        let solver_error = |e: NewtonError| IntegratorError::Solver(e.to_string());
        let asm = TangentAssembler::new(system, self.tangent).map_err(solver_error)?;
        let kind = matrix_kind(system, self.tangent);
        let mut solver = LinearSolver::new(asm.pattern(), kind).map_err(solver_error)?;
        solver.set_precision(self.precision);
        solver.set_threads(self.threads);
        let (dof, dim) = (system.dof(), asm.dim());
        Ok(Box::new(LinearizedStepper {
            values: vec![0.0; asm.pattern().nnz()],
            lower_only: kind == MatrixKind::SymmetricPositiveDefinite,
            asm,
            solver,
            f: vec![0.0; dof],
            kv: vec![0.0; dof],
            rhs: vec![0.0; dim],
            rhs_saved: vec![0.0; if self.lagged { dim } else { 0 }],
            lagged: self.lagged,
            backoff: LaggedBackoff::default(),
            retries: Retries::new(self.max_halvings, dof),
            stats: EvalStats::default(),
        }))
    }
}

/// Linearized backward Euler set up for one system.
pub(crate) struct LinearizedStepper {
    asm: TangentAssembler,
    /// The solver reads only the lower triangle (SPD kind): assemble only that.
    lower_only: bool,
    solver: LinearSolver,
    values: Vec<f64>,
    f: Vec<f64>,
    kv: Vec<f64>,
    rhs: Vec<f64>,
    /// The right-hand side kept for the direct solve when lagged CG does not converge.
    rhs_saved: Vec<f64>,
    lagged: bool,
    backoff: LaggedBackoff,
    retries: Retries,
    stats: EvalStats,
}

impl ImplicitAttempt for LinearizedStepper {
    /// One linear solve; the state changes only on success.
    fn attempt(&mut self, system: &System, state: &mut State, h: f64) -> Result<u32, NewtonError> {
        system.forces_at(&state.x, &state.v, state.t, &mut self.f);
        self.kv.fill(0.0);
        let assemble = if self.lower_only {
            TangentAssembler::assemble_lower
        } else {
            TangentAssembler::assemble
        };
        assemble(
            &self.asm,
            system,
            &state.x,
            &state.v,
            state.t,
            h,
            h * h,
            &mut self.values,
            Some((&state.v, &mut self.kv)),
        );
        self.stats.force_evals += 1;
        self.stats.jacobian_evals += 1;
        for (fi, &p) in self.asm.free_particles.iter().enumerate() {
            for k in 0..3 {
                let q = 3 * p + k;
                self.rhs[3 * fi + k] = h * (self.f[q] + h * self.kv[q]);
            }
        }
        if self.rhs.iter().any(|r| !r.is_finite()) {
            return Err(NewtonError::NonFiniteResidual { iter: 0 });
        }
        if !self.lagged_solve()? {
            self.solver.factorize(&self.values)?;
            self.solver.solve_in_place(&mut self.rhs)?;
        }
        for (fi, &p) in self.asm.free_particles.iter().enumerate() {
            for k in 0..3 {
                let q = 3 * p + k;
                state.v[q] += self.rhs[3 * fi + k];
                state.x[q] += h * state.v[q];
            }
        }
        state.t += h;
        Ok(0)
    }
}

impl LinearizedStepper {
    /// Lagged steps: CG on this step's matrix preconditioned by the last factorization.
    /// `Ok(true)` when it converged (the solution is in `rhs`), `Ok(false)` when the step must
    /// factorize: not lagged, no factorization yet, backing off, or CG did not converge (`rhs`
    /// restored). After `m` failures in a row the next `2^m - 1` attempts factorize without
    /// trying CG (`m` at most [`LAGGED_MAX_BACKOFF`]), so moving scenes waste few iterations.
    fn lagged_solve(&mut self) -> Result<bool, NewtonError> {
        if !self.lagged {
            return Ok(false);
        }
        if self.backoff.skip > 0 {
            self.backoff.skip -= 1;
            return Ok(false);
        }
        self.rhs_saved.copy_from_slice(&self.rhs);
        match self.solver.solve_preconditioned(
            &self.values,
            &mut self.rhs,
            LAGGED_CG_TOLERANCE,
            LAGGED_MAX_CG_ITERATIONS,
        ) {
            Ok(_) => {
                self.backoff.failures = 0;
                Ok(true)
            }
            Err(e @ (NewtonError::NotFactorized | NewtonError::LinearNotConverged { .. })) => {
                if matches!(e, NewtonError::LinearNotConverged { .. }) {
                    self.backoff.failures = (self.backoff.failures + 1).min(LAGGED_MAX_BACKOFF);
                    self.backoff.skip = (1 << self.backoff.failures) - 1;
                    self.backoff.cg_failures += 1;
                }
                self.rhs.copy_from_slice(&self.rhs_saved);
                Ok(false)
            }
            Err(e) => Err(e),
        }
    }
}

/// The back-off state of lagged steps.
#[derive(Debug, Default)]
struct LaggedBackoff {
    /// CG failures in a row (capped at [`LAGGED_MAX_BACKOFF`]).
    failures: u32,
    /// Attempts left that factorize without trying CG.
    skip: u32,
    /// Every CG attempt that did not converge.
    cg_failures: u64,
}

impl Stepper for LinearizedStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        // Taken out and put back (no allocation): the retries drive `self` as the attempt.
        let mut retries = std::mem::take(&mut self.retries);
        let result = retries.step(self, system, state, dt);
        self.retries = retries;
        result
    }

    fn stats(&self) -> EvalStats {
        let solver = self.solver.stats();
        EvalStats {
            cholesky_fallbacks: solver.llt_failures as u64,
            f64_fallbacks: solver.f64_fallbacks as u64,
            mixed_factorizations: solver.mixed_factorizations as u64,
            // The solver's count: a mixed-precision solve that stalls refactorizes in f64.
            factorizations: solver.factorizations as u64,
            // Refinement corrections after the first f32 solve (0 with an f64 factor), plus
            // every factor application of lagged CG.
            linear_iterations: solver.linear_iterations as u64,
            rejected_steps: self.retries.total,
            // Lagged steps: CG tries that did not converge, so the step refactorized.
            refactorizations: self.backoff.cg_failures,
            ..self.stats
        }
    }
}
