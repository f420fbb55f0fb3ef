use crate::method::check_step;
use crate::{
    ButcherTableau, EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, OdeSystem,
    ParticleOde, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};

/// One explicit Runge-Kutta stepper for every [`ButcherTableau`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExplicitRk {
    /// The method's coefficients.
    pub tableau: ButcherTableau,
    description: &'static str,
    kind: MethodKind,
}

/// Stage buffers of an explicit Runge-Kutta step, allocated once.
#[derive(Debug, Clone)]
pub struct RkCache {
    k: Vec<Vec<f64>>,
    stage: Vec<f64>,
    /// Right-hand-side evaluations so far.
    pub rhs_evals: u64,
}

impl ExplicitRk {
    /// A stepper for `tableau`, with a one-line description.
    pub fn new(tableau: ButcherTableau, description: &'static str) -> Self {
        Self {
            tableau,
            description,
            kind: MethodKind::Explicit,
        }
    }

    /// Forward Euler.
    pub fn forward_euler() -> Self {
        Self::new(
            ButcherTableau::forward_euler(),
            "y' = y + dt f(t, y): one evaluation, order 1, unstable on undamped oscillations",
        )
    }

    /// Heun's method.
    pub fn heun() -> Self {
        Self::new(
            ButcherTableau::heun(),
            "explicit trapezoid on an Euler predictor: two evaluations, order 2",
        )
    }

    /// Explicit midpoint.
    pub fn midpoint() -> Self {
        Self::new(
            ButcherTableau::midpoint(),
            "y' = y + dt f(t + dt/2, y + dt/2 f(t, y)): two evaluations, order 2",
        )
    }

    /// Classic RK4.
    pub fn rk4() -> Self {
        Self::new(
            ButcherTableau::rk4(),
            "classic fourth-order Runge-Kutta: four evaluations, order 4",
        )
    }

    /// Buffers to step a first-order system of dimension `dim`.
    pub fn cache(&self, dim: usize) -> RkCache {
        RkCache {
            k: vec![vec![0.0; dim]; self.tableau.stages()],
            stage: vec![0.0; dim],
            rhs_evals: 0,
        }
    }

    /// One step of `y' = f(t, y)` from `(t, y)` to `t + dt`, in place, allocation-free.
    /// Returns the potential energy at the start `(t, y)` if the system reports one with its
    /// first evaluation ([`OdeSystem::rhs_and_potential`]).
    ///
    /// `k_i = f(t + c_i dt, y + dt sum_j a_ij k_j)`, `y' = y + dt sum_i b_i k_i`.
    pub fn step_ode(
        &self,
        cache: &mut RkCache,
        ode: &dyn OdeSystem,
        t: f64,
        y: &mut [f64],
        dt: f64,
    ) -> Option<f64> {
        let tab = &self.tableau;
        // An explicit tableau's first stage is f(t, y) itself (c_1 = 0, no a_1j).
        let mut potential = None;
        for i in 0..tab.stages() {
            cache.stage.copy_from_slice(y);
            for (j, &aij) in tab.a[i].iter().enumerate() {
                if aij != 0.0 {
                    let kj = &cache.k[j];
                    for (s, &kv) in cache.stage.iter_mut().zip(kj) {
                        *s += dt * aij * kv;
                    }
                }
            }
            let (_, rest) = cache.k.split_at_mut(i);
            if i == 0 && tab.c[0] == 0.0 {
                potential = ode.rhs_and_potential(t, &cache.stage, &mut rest[0]);
            } else {
                ode.rhs(t + tab.c[i] * dt, &cache.stage, &mut rest[0]);
            }
            cache.rhs_evals += 1;
        }
        for (i, &bi) in tab.b.iter().enumerate() {
            if bi != 0.0 {
                for (yv, &kv) in y.iter_mut().zip(&cache.k[i]) {
                    *yv += dt * bi * kv;
                }
            }
        }
        potential
    }
}

struct RkStepper {
    rk: ExplicitRk,
    cache: RkCache,
    y: Vec<f64>,
}

impl Integrator for ExplicitRk {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: self.tableau.name,
            order: self.tableau.order,
            kind: self.kind,
            description: self.description,
            first_order_form: true,
        }
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        let dim = 2 * system.dof();
        Ok(Box::new(RkStepper {
            rk: self.clone(),
            cache: self.cache(dim),
            y: vec![0.0; dim],
        }))
    }
}

impl Stepper for RkStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, dt)?;
        let n = system.dof();
        self.y[..n].copy_from_slice(&state.x);
        self.y[n..].copy_from_slice(&state.v);
        let potential = self.rk.step_ode(
            &mut self.cache,
            &ParticleOde { system },
            state.t,
            &mut self.y,
            dt,
        );
        state.x.copy_from_slice(&self.y[..n]);
        state.v.copy_from_slice(&self.y[n..]);
        state.t += dt;
        Ok(StepReport {
            start_potential_energy: potential,
            ..StepReport::default()
        })
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.cache.rhs_evals,
            ..EvalStats::default()
        }
    }
}
