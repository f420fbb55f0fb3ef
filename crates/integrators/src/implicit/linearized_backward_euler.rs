//! Linearized backward Euler (Baraff & Witkin 1998): one linear solve per step.
use super::assembly::TangentAssembler;
use super::retry::{ImplicitAttempt, Retries};
use super::{matrix_kind, TangentMode};
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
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
}

impl Default for LinearizedBackwardEuler {
    fn default() -> Self {
        Self {
            tangent: TangentMode::Definite,
            max_halvings: 6,
            precision: FactorPrecision::Auto,
            threads: 1,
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
        self.solver.factorize(&self.values)?;
        self.solver.solve_in_place(&mut self.rhs)?;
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
            // The solver's count: a mixed-precision solve that stalls refactorizes in f64.
            factorizations: solver.factorizations as u64,
            // Refinement corrections after the first f32 solve (0 with an f64 factor).
            linear_iterations: solver.linear_iterations as u64,
            rejected_steps: self.retries.total,
            ..self.stats
        }
    }
}
