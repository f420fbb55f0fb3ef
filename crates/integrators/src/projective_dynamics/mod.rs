//! Projective dynamics: backward Euler in positions by local/global iterations against one
//! constant, prefactored matrix (Liu, Bargteil, O'Brien, Kavan 2013; Bouaziz et al. 2014),
//! optionally accelerated by Chebyshev (Wang 2015) or L-BFGS (Liu, Bouaziz, Kavan 2017).
//! Formulas in `docs/methods.md`, section "Projective dynamics".
mod global;
mod lbfgs;
mod springs;

use crate::method::check_step;
use crate::spring_constraints::SpringConstraints;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use global::{GlobalMatrix, PINNED};
use lbfgs::Lbfgs;
use timestep_kernels::PdSprings;
use timestep_model::{ModelError, State, System};

/// How projective dynamics accelerates its local/global iterations (`--accelerate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Acceleration {
    /// Plain local/global iterations.
    None,
    /// Chebyshev semi-iteration (Wang 2015), spectral radius measured at the first step.
    Chebyshev,
    /// L-BFGS on backward Euler's incremental potential, the global matrix as initial Hessian
    /// (the default: the most accurate per frame of CPU on the standard cloths,
    /// docs/benchmarks.md, "Frame budget").
    #[default]
    Lbfgs,
}

impl Acceleration {
    /// Every choice, in CLI order.
    pub const ALL: [Acceleration; 3] = [
        Acceleration::None,
        Acceleration::Chebyshev,
        Acceleration::Lbfgs,
    ];

    /// CLI name (`none`, `chebyshev`, `lbfgs`).
    pub fn as_str(self) -> &'static str {
        match self {
            Acceleration::None => "none",
            Acceleration::Chebyshev => "chebyshev",
            Acceleration::Lbfgs => "lbfgs",
        }
    }

    /// The choice with this CLI name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.as_str() == name)
    }
}

/// Plain iterations run once, at a stepper's first step, to measure the contraction rate
/// that Chebyshev's spectral radius estimate is taken from.
pub const CHEBYSHEV_CALIBRATION_ITERATIONS: usize = 20;

/// Upper clamp of the Chebyshev spectral radius estimate.
pub const CHEBYSHEV_MAX_RADIUS: f64 = 0.999;

/// Under-relaxation `gamma` of the Chebyshev update (Wang 2015 uses 0.9 for PD).
pub const CHEBYSHEV_RELAXATION: f64 = 0.9;

/// L-BFGS history length (pairs `s, y`), restarted every step.
pub const LBFGS_HISTORY: usize = 5;

/// Projective dynamics with `iterations` local/global iterations per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProjectiveDynamics {
    /// Local/global (or L-BFGS) iterations per step (>= 1; default 10).
    pub iterations: usize,
    /// Acceleration of the iterations.
    pub accelerate: Acceleration,
}

impl Default for ProjectiveDynamics {
    fn default() -> Self {
        Self {
            iterations: 10,
            accelerate: Acceleration::default(),
        }
    }
}

impl Integrator for ProjectiveDynamics {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: "projective-dynamics",
            order: 1,
            kind: MethodKind::Implicit,
            description:
                "backward Euler in positions by local/global iterations on one prefactored matrix (Liu et al. 2013)",
            first_order_form: false,
        }
    }

    fn iterations(&self) -> Option<usize> {
        Some(self.iterations)
    }

    fn acceleration(&self) -> Option<Acceleration> {
        Some(self.accelerate)
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        if self.iterations == 0 {
            return Err(IntegratorError::ZeroIterations {
                name: "projective-dynamics",
            });
        }
        if system.particles().free_count() == 0 {
            return Err(ModelError::AllPinned {
                count: system.particle_count(),
            }
            .into());
        }
        let split = SpringConstraints::new(system);
        let global = GlobalMatrix::new(system.particles().inverse_masses(), &split.springs)
            .map_err(|e| IntegratorError::Solver(e.to_string()))?;
        let terms = springs::spring_terms(&split.springs, &global.free_index, global.nf);
        let m = 3 * global.nf;
        Ok(Box::new(PdStepper {
            iterations: self.iterations,
            accelerate: self.accelerate,
            f: vec![0.0; system.dof()],
            y: vec![0.0; m],
            x0: vec![0.0; m],
            base: vec![0.0; m],
            xs: vec![0.0; m],
            rhs: vec![0.0; m],
            prev: vec![0.0; m],
            lbfgs: Lbfgs::new(m, LBFGS_HISTORY),
            chebyshev_radius: None,
            split,
            global,
            terms,
            evals: 0,
            solves: 0,
        }))
    }
}

struct PdStepper {
    iterations: usize,
    accelerate: Acceleration,
    split: SpringConstraints,
    global: GlobalMatrix,
    terms: PdSprings,
    /// Forces of everything but springs, spring damping and drag (N), flat `3n`.
    f: Vec<f64>,
    /// Inertial target `x + h v + h^2 a_other` of the free particles, column-major `3 nf`.
    y: Vec<f64>,
    /// Start-of-step positions of the free particles, column-major.
    x0: Vec<f64>,
    /// The constant part of the right-hand side: `M y / h^2 + drag x / h` plus pinned coupling.
    base: Vec<f64>,
    /// The iterate X.
    xs: Vec<f64>,
    /// Right-hand side, then the global step's solution.
    rhs: Vec<f64>,
    /// The iterate before the last (Chebyshev), or scratch.
    prev: Vec<f64>,
    lbfgs: Lbfgs,
    /// Chebyshev's spectral radius estimate, measured at the first step.
    chebyshev_radius: Option<f64>,
    evals: u64,
    solves: u64,
}

impl PdStepper {
    /// The step's constant data from `state`: `y`, `x0`, `base`, the springs' start vectors.
    fn prepare(&mut self, system: &System, state: &State, h: f64) {
        let nf = self.global.nf;
        self.f.fill(0.0);
        if self.split.has_other_forces(false) {
            self.split
                .add_other_forces(system, &state.x, &state.v, state.t, false, &mut self.f);
            self.evals += 1;
        }
        let masses = system.particles().masses();
        let (inv_h2, drag_h) = (1.0 / (h * h), self.split.drag / h);
        for (p, &row) in self.global.free_index.iter().enumerate() {
            if row == PINNED {
                continue;
            }
            for c in 0..3 {
                let (x, v, f) = (state.x[3 * p + c], state.v[3 * p + c], self.f[3 * p + c]);
                let y = x + h * v + h * h * (f / masses[p]);
                self.y[c * nf + row] = y;
                self.x0[c * nf + row] = x;
                self.base[c * nf + row] = masses[p] * inv_h2 * y + drag_h * x;
            }
        }
        self.terms.start_step(&state.x, h, &mut self.base);
    }

    /// One local/global iteration from `xs` into `rhs` (the local step's projections, then
    /// the solve).
    fn local_global(&mut self, x: &[f64]) -> Result<(), StepError> {
        self.rhs.copy_from_slice(&self.base);
        self.terms.add_projections(&self.xs, x, &mut self.rhs);
        self.global
            .factor
            .solve(&mut self.rhs)
            .map_err(solve_error)?;
        self.solves += 1;
        Ok(())
    }

    fn plain(&mut self, x: &[f64]) -> Result<(), StepError> {
        for _ in 0..self.iterations {
            self.local_global(x)?;
            std::mem::swap(&mut self.xs, &mut self.rhs);
        }
        Ok(())
    }

    /// The contraction rate of plain iterations from `y`: `(|dX_20| / |dX_10|)^(1/10)`,
    /// clamped to `[0, CHEBYSHEV_MAX_RADIUS]`; 0 when the iterations have converged.
    fn measure_radius(&mut self, x: &[f64]) -> Result<f64, StepError> {
        self.xs.copy_from_slice(&self.y);
        let (mut early, mut late) = (0.0, 0.0);
        for k in 1..=CHEBYSHEV_CALIBRATION_ITERATIONS {
            self.local_global(x)?;
            let step = distance(&self.rhs, &self.xs);
            std::mem::swap(&mut self.xs, &mut self.rhs);
            if k == CHEBYSHEV_CALIBRATION_ITERATIONS / 2 {
                early = step;
            }
            late = step;
        }
        self.xs.copy_from_slice(&self.y);
        let span = (CHEBYSHEV_CALIBRATION_ITERATIONS / 2) as f64;
        let rho = (late / early).powf(1.0 / span);
        Ok(if rho.is_finite() {
            rho.clamp(0.0, CHEBYSHEV_MAX_RADIUS)
        } else {
            0.0
        })
    }

    /// Chebyshev semi-iteration (Wang 2015): after one plain iteration,
    /// `X_k+1 = w_k+1 (gamma (X^ - X_k) + X_k - X_k-1) + X_k-1` with `w_2 = 2 / (2 - rho^2)`,
    /// `w_k+1 = 4 / (4 - rho^2 w_k)` and `gamma` [`CHEBYSHEV_RELAXATION`].
    fn chebyshev(&mut self, x: &[f64]) -> Result<(), StepError> {
        let rho = match self.chebyshev_radius {
            Some(rho) => rho,
            None => {
                let rho = self.measure_radius(x)?;
                self.chebyshev_radius = Some(rho);
                rho
            }
        };
        let rho2 = rho * rho;
        let mut omega = 1.0;
        for k in 0..self.iterations {
            self.local_global(x)?;
            if k == 0 {
                // The first iterate is the plain one (exact for linear springs).
                self.prev.copy_from_slice(&self.xs);
                std::mem::swap(&mut self.xs, &mut self.rhs);
                continue;
            }
            omega = if k == 1 {
                2.0 / (2.0 - rho2)
            } else {
                4.0 / (4.0 - rho2 * omega)
            };
            for ((xk, prev), hat) in self.xs.iter_mut().zip(self.prev.iter_mut()).zip(&self.rhs) {
                let next = omega * (CHEBYSHEV_RELAXATION * (hat - *xk) + *xk - *prev) + *prev;
                *prev = *xk;
                *xk = next;
            }
        }
        Ok(())
    }

    fn lbfgs(&mut self, system: &System, x: &[f64], h: f64) -> Result<(), StepError> {
        let (iterations, drag) = (self.iterations, self.split.drag);
        let Self {
            lbfgs,
            terms,
            global,
            xs,
            y,
            x0,
            solves,
            ..
        } = self;
        let inertia = lbfgs::Inertia {
            free_index: &global.free_index,
            nf: global.nf,
            y,
            x0,
            drag,
            masses: system.particles().masses(),
            h,
        };
        *solves += lbfgs.minimize(iterations, xs, x, &inertia, terms, &mut global.factor)?;
        Ok(())
    }
}

/// Euclidean distance of two vectors.
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

fn solve_error(e: timestep_newton::NewtonError) -> StepError {
    StepError::SolveFailed {
        t: f64::NAN,
        dt: f64::NAN,
        retries: 0,
        reason: e.to_string(),
    }
}

/// Put the time and step into a solve error.
fn at(err: StepError, t: f64, dt: f64) -> StepError {
    match err {
        StepError::SolveFailed {
            retries, reason, ..
        } => StepError::SolveFailed {
            t,
            dt,
            retries,
            reason,
        },
        other => other,
    }
}

impl Stepper for PdStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, h)?;
        let masses = system.particles().masses();
        self.global
            .factor_for(h, masses, self.split.drag, &self.split.springs)
            .map_err(|e| at(solve_error(e), state.t, h))?;
        self.prepare(system, state, h);
        self.xs.copy_from_slice(&self.y);
        let x = &state.x;
        let result = match self.accelerate {
            Acceleration::None => self.plain(x),
            Acceleration::Chebyshev => self.chebyshev(x),
            Acceleration::Lbfgs => self.lbfgs(system, x, h),
        };
        result.map_err(|e| at(e, state.t, h))?;
        let nf = self.global.nf;
        let inv_h = 1.0 / h;
        for (p, &row) in self.global.free_index.iter().enumerate() {
            if row == PINNED {
                continue;
            }
            for c in 0..3 {
                let new = self.xs[c * nf + row];
                state.v[3 * p + c] = (new - state.x[3 * p + c]) * inv_h;
                state.x[3 * p + c] = new;
            }
        }
        state.t += h;
        Ok(StepReport::default())
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            factorizations: self.global.factorizations,
            linear_iterations: self.solves,
            ..EvalStats::default()
        }
    }
}
