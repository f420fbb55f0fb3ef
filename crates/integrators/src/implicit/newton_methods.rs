//! Backward Euler, implicit midpoint and BDF2: one stage equation each, solved by Newton,
//! retried as two half steps when Newton fails.
use super::assembly::TangentAssembler;
use super::options::{ImplicitOptions, LinearSolverChoice, MAX_COEFFICIENT_CHANGE};
use super::retry::{ImplicitAttempt, Retries};
use super::{matrix_kind, StageBuffers, StageCoefficients, StageProblem, TangentMode};
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use timestep_model::{ModelError, State, System};
use timestep_newton::{MatrixKind, NewtonError, NewtonOptions, NewtonSolver};

/// Which stage equation a step solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scheme {
    BackwardEuler,
    ImplicitMidpoint,
    Bdf2,
}

macro_rules! implicit_method {
    ($(#[$doc:meta])* $name:ident, $scheme:expr, $info:expr, $defaults:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            /// Solver options.
            pub options: ImplicitOptions,
        }

        impl Default for $name {
            fn default() -> Self {
                Self { options: $defaults }
            }
        }

        impl Integrator for $name {
            fn info(&self) -> MethodInfo {
                $info
            }

            fn tangent(&self) -> Option<TangentMode> {
                Some(self.options.tangent)
            }

            fn linear_solver(&self) -> Option<LinearSolverChoice> {
                Some(self.options.linear_solver)
            }

            fn threads(&self) -> Option<usize> {
                Some(self.options.threads)
            }

            fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
                Ok(Box::new(ImplicitStepper::new(system, $scheme, self.options)?))
            }
        }
    };
}

implicit_method!(
    /// Backward Euler in velocity form: `M (v' - v) = dt F(x + dt v', v', t + dt)`, `x' = x + dt v'`.
    BackwardEuler,
    Scheme::BackwardEuler,
    MethodInfo {
        name: "backward-euler",
        order: 1,
        kind: MethodKind::Implicit,
        description: "modified Newton (one factorization per step; --linear-solver full-newton for full Newton) on M (v' - v) = dt F(x + dt v', v'): order 1, L-stable, damps",
        first_order_form: false,
    },
    ImplicitOptions::default()
);

implicit_method!(
    /// Implicit midpoint: `v' = v + dt a((x + x')/2, (v + v')/2)`, `x' = x + dt (v + v')/2`.
    ImplicitMidpoint,
    Scheme::ImplicitMidpoint,
    MethodInfo {
        name: "implicit-midpoint",
        order: 2,
        kind: MethodKind::Implicit,
        description: "Newton on the midpoint rule: order 2, symplectic, A-stable (linear theory only)",
        first_order_form: false,
    },
    ImplicitOptions::midpoint()
);

implicit_method!(
    /// BDF2: `v' = (4v - v_prev)/3 + (2 dt/3) a(x', v')`, `x' = (4x - x_prev)/3 + (2 dt/3) v'`,
    /// started (and restarted after a change of step) by one backward Euler step.
    Bdf2,
    Scheme::Bdf2,
    MethodInfo {
        name: "bdf2",
        order: 2,
        kind: MethodKind::Implicit,
        description: "two-step backward differentiation, Newton solve: order 2, L-stable",
        first_order_form: false,
    },
    ImplicitOptions::default()
);

/// An implicit method set up for one system.
struct ImplicitStepper {
    scheme: Scheme,
    asm: TangentAssembler,
    kind: MatrixKind,
    energy_merit: bool,
    buf: StageBuffers,
    solver: NewtonSolver,
    linear_solver: LinearSolverChoice,
    /// Coefficients `(a b, a c)` of the matrix the held factorization was computed for.
    factored_coefficients: (f64, f64),
    retries: Retries,
    /// Free unknowns (new velocity).
    w: Vec<f64>,
    /// BDF2 history: the state one step back and that step's size.
    prev_x: Vec<f64>,
    prev_v: Vec<f64>,
    prev_dt: f64,
    /// Time of the state the history leads to (NaN: no history).
    history_t: f64,
    stats: EvalStats,
}

impl ImplicitStepper {
    fn new(
        system: &System,
        scheme: Scheme,
        options: ImplicitOptions,
    ) -> Result<Self, IntegratorError> {
        let free = system.particles().free_count();
        if free == 0 {
            return Err(ModelError::AllPinned {
                count: system.particle_count(),
            }
            .into());
        }
        let asm = TangentAssembler::new(system, options.tangent)
            .map_err(|e| IntegratorError::Solver(e.to_string()))?;
        let kind = matrix_kind(system, options.tangent);
        let energy_merit = options.energy_merit && system.is_variational();
        let dof = system.dof();
        let mut buf = StageBuffers::new(dof, asm.dim());
        let problem = StageProblem {
            system,
            asm: &asm,
            buf: &mut buf,
            coef: StageCoefficients {
                a: 0.0,
                b: 0.0,
                c: 1.0,
                t: 0.0,
            },
            kind,
            energy_merit,
        };
        let newton = NewtonOptions {
            reuse: options.linear_solver.reuse(),
            ..options.newton
        };
        let mut solver = NewtonSolver::new(&problem, newton)
            .map_err(|e| IntegratorError::Solver(e.to_string()))?;
        solver.set_precision(options.linear_solver.precision());
        solver.set_threads(options.threads);
        let dim = asm.dim();
        Ok(Self {
            scheme,
            asm,
            kind,
            energy_merit,
            buf,
            solver,
            linear_solver: options.linear_solver,
            factored_coefficients: (f64::NAN, f64::NAN),
            retries: Retries::new(options.max_halvings, dof),
            w: vec![0.0; dim],
            prev_x: vec![0.0; dof],
            prev_v: vec![0.0; dof],
            prev_dt: f64::NAN,
            history_t: f64::NAN,
            stats: EvalStats::default(),
        })
    }

    /// Set up the stage equation of a step of size `h` from `state` with `scheme`: the
    /// buffers `x_hat`, `v_off`, `v_hat_free`, and the coefficients.
    fn stage(&mut self, state: &State, h: f64, scheme: Scheme) -> StageCoefficients {
        let b = &mut self.buf;
        match scheme {
            Scheme::BackwardEuler => {
                b.x_hat.copy_from_slice(&state.x);
                b.v_off.fill(0.0);
                self.asm.gather(&state.v, &mut b.v_hat_free);
                StageCoefficients {
                    a: h,
                    b: h,
                    c: 1.0,
                    t: state.t + h,
                }
            }
            Scheme::ImplicitMidpoint => {
                // Midpoint arguments: x + h (v + w)/4 and (v + w)/2.
                for k in 0..state.x.len() {
                    b.x_hat[k] = state.x[k] + 0.25 * h * state.v[k];
                    b.v_off[k] = 0.5 * state.v[k];
                }
                self.asm.gather(&state.v, &mut b.v_hat_free);
                StageCoefficients {
                    a: h,
                    b: 0.25 * h,
                    c: 0.5,
                    t: state.t + 0.5 * h,
                }
            }
            Scheme::Bdf2 => {
                for k in 0..state.x.len() {
                    b.x_hat[k] = (4.0 * state.x[k] - self.prev_x[k]) / 3.0;
                    b.v_off[k] = (4.0 * state.v[k] - self.prev_v[k]) / 3.0; // v_hat, gathered below
                }
                self.asm.gather(&b.v_off, &mut b.v_hat_free);
                b.v_off.fill(0.0);
                let g = 2.0 * h / 3.0;
                StageCoefficients {
                    a: g,
                    b: g,
                    c: 1.0,
                    t: state.t + h,
                }
            }
        }
    }

    /// One attempt at a step of size `h` with `scheme`; the state changes only on success.
    fn attempt_with(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
        scheme: Scheme,
    ) -> Result<u32, NewtonError> {
        let coef = self.stage(state, h, scheme);
        self.asm.gather(&state.v, &mut self.w);
        if self.linear_solver == LinearSolverChoice::Lagged {
            let (ab, ac) = self.factored_coefficients;
            // NaN (no factorization yet) counts as changed.
            let changed = |new: f64, old: f64| {
                let close = (new / old - 1.0).abs() <= MAX_COEFFICIENT_CHANGE;
                !close
            };
            if changed(coef.a * coef.b, ab) || changed(coef.a * coef.c, ac) {
                self.solver.refresh_factorization();
            }
        }
        let mut problem = StageProblem {
            system,
            asm: &self.asm,
            buf: &mut self.buf,
            coef,
            kind: self.kind,
            energy_merit: self.energy_merit,
        };
        let result = self.solver.solve(&mut problem, &mut self.w).map(|_| ());
        let report = self.solver.report();
        if report.factorizations > 0 {
            self.factored_coefficients = (coef.a * coef.b, coef.a * coef.c);
        }
        self.stats.newton_iterations += report.iterations as u64;
        self.stats.jacobian_evals += report.factorizations as u64;
        self.stats.factorizations += report.factorizations as u64;
        self.stats.refactorizations += report.refactorizations as u64;
        self.stats.linear_iterations += report.linear_iterations as u64;
        self.stats.force_evals += report.residual_evals as u64;
        let iters = report.iterations as u32;
        result?;
        // Accept: history first (BDF2), then the new state on the free particles.
        self.prev_x.copy_from_slice(&state.x);
        self.prev_v.copy_from_slice(&state.v);
        self.prev_dt = h;
        let b = &self.buf;
        for (f, &p) in self.asm.free_particles.iter().enumerate() {
            for k in 0..3 {
                let (d, q) = (3 * f + k, 3 * p + k);
                let w = self.w[d];
                state.x[q] = match scheme {
                    Scheme::ImplicitMidpoint => state.x[q] + 0.5 * h * (state.v[q] + w),
                    _ => b.x_hat[q] + coef.b * w,
                };
                state.v[q] = w;
            }
        }
        state.t += h;
        self.history_t = state.t;
        Ok(iters)
    }
}

impl ImplicitAttempt for ImplicitStepper {
    fn attempt(&mut self, system: &System, state: &mut State, h: f64) -> Result<u32, NewtonError> {
        // BDF2 needs history for this very step size; otherwise (first step, after a
        // retry, a shortened last step) it takes a backward Euler step.
        let scheme = match self.scheme {
            Scheme::Bdf2 if self.history_t == state.t && self.prev_dt == h => Scheme::Bdf2,
            Scheme::Bdf2 => Scheme::BackwardEuler,
            s => s,
        };
        self.attempt_with(system, state, h, scheme)
    }
}

impl Stepper for ImplicitStepper {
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
        self.history_t = if result.is_ok() { state.t } else { f64::NAN };
        result
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            cholesky_fallbacks: self.solver.linear_solver().stats().llt_failures as u64,
            f64_fallbacks: self.solver.linear_solver().stats().f64_fallbacks as u64,
            mixed_factorizations: self.solver.linear_solver().stats().mixed_factorizations as u64,
            rejected_steps: self.retries.total,
            ..self.stats
        }
    }

    fn reset(&mut self) {
        self.history_t = f64::NAN;
        self.solver.refresh_factorization();
    }

    fn history_len(&self) -> usize {
        usize::from(self.scheme == Scheme::Bdf2)
    }

    fn set_previous(&mut self, previous: &State, dt: f64) -> bool {
        if self.scheme != Scheme::Bdf2 || previous.x.len() != self.prev_x.len() {
            return false;
        }
        self.prev_x.copy_from_slice(&previous.x);
        self.prev_v.copy_from_slice(&previous.v);
        self.prev_dt = dt;
        self.history_t = previous.t + dt;
        true
    }
}
