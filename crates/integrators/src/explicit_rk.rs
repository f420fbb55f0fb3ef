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
    /// Stage value `g_(s-1)` of a pair with a stiffness test (empty otherwise).
    penultimate: Vec<f64>,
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

    /// Bogacki-Shampine 3(2), as a fixed-step method its order-3 weights.
    pub fn bs3() -> Self {
        Self::new(
            ButcherTableau::bs3(),
            "Bogacki-Shampine 3(2) pair: error-controlled steps (--rtol/--atol), FSAL, 3 evaluations per step",
        )
    }

    /// Dormand-Prince 5(4), as a fixed-step method its order-5 weights.
    pub fn dopri5() -> Self {
        Self::new(
            ButcherTableau::dopri5(),
            "Dormand-Prince 5(4) pair: error-controlled steps (--rtol/--atol), FSAL, dense output, stiffness test",
        )
    }

    /// Tsitouras 5(4), as a fixed-step method its order-5 weights.
    pub fn tsit5() -> Self {
        Self::new(
            ButcherTableau::tsit5(),
            "Tsitouras 5(4) pair: error-controlled steps (--rtol/--atol), FSAL, dense output, stiffness test",
        )
    }

    /// Buffers to step a first-order system of dimension `dim`.
    pub fn cache(&self, dim: usize) -> RkCache {
        let stiff = self
            .tableau
            .embedded
            .as_ref()
            .is_some_and(|e| e.stiffness.is_some());
        RkCache {
            k: vec![vec![0.0; dim]; self.tableau.stages()],
            stage: vec![0.0; dim],
            penultimate: if stiff { vec![0.0; dim] } else { Vec::new() },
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
        // An explicit tableau's first stage is f(t, y) itself (c_1 = 0, no a_1j). A FSAL
        // pair's last stage (weight 0) only serves the next step and the error estimate.
        let fsal = tab.embedded.as_ref().is_some_and(|e| e.fsal);
        let stages = tab.stages() - usize::from(fsal);
        let mut potential = None;
        for i in 0..stages {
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

    /// One trial step of an embedded pair from `(t, y0)` to `y1 = y0 + h sum_i b_i k_i`,
    /// every stage evaluated (the FSAL last one at `(t + h, y1)`), `y0` untouched; the
    /// stages stay in `cache` for [`error_norm`](Self::error_norm),
    /// [`dense_output`](Self::dense_output) and [`stiffness_estimate`](Self::stiffness_estimate).
    /// With `first_stage_known`, `k_1 = f(t, y0)` is taken from the cache as left by
    /// [`reuse_last_stage`](Self::reuse_last_stage) or a rejected trial from the same `y0`.
    /// Allocation-free.
    #[allow(clippy::too_many_arguments)]
    pub fn trial_step(
        &self,
        cache: &mut RkCache,
        ode: &dyn OdeSystem,
        t: f64,
        y0: &[f64],
        y1: &mut [f64],
        dt: f64,
        first_stage_known: bool,
    ) -> TrialStep {
        let tab = &self.tableau;
        let s = tab.stages();
        let stiff = !cache.penultimate.is_empty();
        let mut report = TrialStep::default();
        for i in usize::from(first_stage_known)..s {
            cache.stage.copy_from_slice(y0);
            for (j, &aij) in tab.a[i].iter().enumerate() {
                if aij != 0.0 {
                    let kj = &cache.k[j];
                    for (g, &kv) in cache.stage.iter_mut().zip(kj) {
                        *g += dt * aij * kv;
                    }
                }
            }
            let (_, rest) = cache.k.split_at_mut(i);
            if i == 0 {
                report.start_potential = ode.rhs_and_potential(t, &cache.stage, &mut rest[0]);
            } else if i == s - 1 {
                report.end_potential =
                    ode.rhs_and_potential(t + tab.c[i] * dt, &cache.stage, &mut rest[0]);
            } else {
                ode.rhs(t + tab.c[i] * dt, &cache.stage, &mut rest[0]);
            }
            cache.rhs_evals += 1;
            if stiff && i == s - 2 {
                cache.penultimate.copy_from_slice(&cache.stage);
            }
        }
        y1.copy_from_slice(y0);
        for (i, &bi) in tab.b.iter().enumerate() {
            if bi != 0.0 {
                for (yv, &kv) in y1.iter_mut().zip(&cache.k[i]) {
                    *yv += dt * bi * kv;
                }
            }
        }
        if !tab.embedded.as_ref().is_some_and(|e| e.fsal) {
            report.end_potential = None;
        }
        report
    }

    /// RMS norm of the trial step's error estimate `e = h sum_i (b_i - b^_i) k_i`, each
    /// component scaled by `atol + rtol max(|y0_i|, |y1_i|)` (HW I, II.4, (4.11)):
    /// `err = sqrt(mean((e_i / sc_i)^2))`; the step is accepted when `err <= 1`. NaN when
    /// the trial is not finite, infinite for a plain tableau (no estimate).
    pub fn error_norm(
        &self,
        cache: &RkCache,
        y0: &[f64],
        y1: &[f64],
        dt: f64,
        rtol: f64,
        atol: f64,
    ) -> f64 {
        let Some(pair) = &self.tableau.embedded else {
            return f64::INFINITY;
        };
        let w = &pair.error_weights;
        let n = y0.len();
        if n == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for (j, &wj) in w.iter().enumerate() {
                if wj != 0.0 {
                    e += wj * cache.k[j][i];
                }
            }
            let sc = atol + rtol * y0[i].abs().max(y1[i].abs());
            let r = dt * e / sc;
            sum += r * r;
        }
        (sum / n as f64).sqrt()
    }

    /// Hairer's estimate of `h |lambda|` for the stiffest mode from the trial step's last two
    /// stages, both at `t + h`: `h |k_s - k_(s-1)| / |y1 - g_(s-1)|` (HW II, IV.2, (2.26)).
    /// `None` for a pair without a stiffness test, or when the two stage values coincide.
    pub fn stiffness_estimate(&self, cache: &RkCache, y1: &[f64], dt: f64) -> Option<f64> {
        if cache.penultimate.is_empty() {
            return None;
        }
        let s = self.tableau.stages();
        let (mut num, mut den) = (0.0, 0.0);
        let (k_last, k_prev) = (&cache.k[s - 1], &cache.k[s - 2]);
        for (i, (&y, &g)) in y1.iter().zip(&cache.penultimate).enumerate() {
            let dk = k_last[i] - k_prev[i];
            let dg = y - g;
            num += dk * dk;
            den += dg * dg;
        }
        (den > 0.0).then(|| dt * (num / den).sqrt())
    }

    /// The dense output of the last trial step from `y0` with step `dt` at
    /// `t + theta dt`, `theta` in `[0, 1]`: `out = y0 + dt sum_i b_i(theta) k_i`. False (and
    /// `out` untouched) for a tableau without dense output.
    pub fn dense_output(
        &self,
        cache: &RkCache,
        y0: &[f64],
        dt: f64,
        theta: f64,
        out: &mut [f64],
    ) -> bool {
        let Some(dense) = self
            .tableau
            .embedded
            .as_ref()
            .and_then(|e| e.dense.as_ref())
        else {
            return false;
        };
        out.copy_from_slice(y0);
        for (k, poly) in cache.k.iter().zip(&dense.coefficients) {
            // b_i(theta) by Horner on theta (p_1 theta + p_2 theta^2 + ...).
            let bi = poly.iter().rev().fold(0.0, |acc, &p| (acc + p) * theta);
            if bi != 0.0 {
                for (o, &kv) in out.iter_mut().zip(k) {
                    *o += dt * bi * kv;
                }
            }
        }
        true
    }

    /// Hairer's starting step (HW I, II.4, p. 169; `hinit` of `dopri5.f`): with RMS norms
    /// scaled by `atol + rtol |y0_i|`, `d0 = |y0|`, `d1 = |f0|`, `h0 = 0.01 d0 / d1` (1e-6 if
    /// either is below 1e-5), `d2 = |f(t + h0, y0 + h0 f0) - f0| / h0`,
    /// `h1 = (0.01 / max(d1, d2))^(1/p)`, `h = min(100 h0, h1, dt_max)`. Two evaluations;
    /// leaves `f(t, y0)` as the first stage, so the next [`trial_step`](Self::trial_step)
    /// from `y0` may pass `first_stage_known`.
    #[allow(clippy::too_many_arguments)]
    pub fn initial_step(
        &self,
        cache: &mut RkCache,
        ode: &dyn OdeSystem,
        t: f64,
        y0: &[f64],
        rtol: f64,
        atol: f64,
        dt_max: f64,
    ) -> f64 {
        let n = y0.len().max(1) as f64;
        let scale = |i: usize| atol + rtol * y0[i].abs();
        let (first, rest) = cache.k.split_at_mut(1);
        let (f0, f1) = (&mut first[0], &mut rest[0]);
        ode.rhs(t, y0, f0);
        let rms = |v: &dyn Fn(usize) -> f64| {
            ((0..y0.len())
                .map(|i| (v(i) / scale(i)).powi(2))
                .sum::<f64>()
                / n)
                .sqrt()
        };
        let d0 = rms(&|i| y0[i]);
        let d1 = rms(&|i| f0[i]);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        }
        .min(dt_max);
        for ((g, &y), &f) in cache.stage.iter_mut().zip(y0).zip(f0.iter()) {
            *g = y + h0 * f;
        }
        ode.rhs(t + h0, &cache.stage, f1);
        cache.rhs_evals += 2;
        let d2 = rms(&|i| f1[i] - f0[i]) / h0;
        let p = f64::from(self.tableau.order);
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / p)
        };
        (100.0 * h0).min(h1).min(dt_max)
    }

    /// After an accepted FSAL step, make its last stage `f(t + h, y1)` the next step's first.
    /// False (nothing done) when the tableau is not FSAL.
    pub fn reuse_last_stage(&self, cache: &mut RkCache) -> bool {
        if !self.tableau.embedded.as_ref().is_some_and(|e| e.fsal) {
            return false;
        }
        let s = self.tableau.stages();
        cache.k.swap(0, s - 1);
        true
    }
}

/// What a trial step of an embedded pair computed besides the new state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrialStep {
    /// Potential energy (J) at the start, when the first stage was evaluated here.
    pub start_potential: Option<f64>,
    /// Potential energy (J) at `y1`, from the FSAL stage.
    pub end_potential: Option<f64>,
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

    fn embedded_pair(&self) -> Option<&ExplicitRk> {
        self.tableau.embedded.is_some().then_some(self)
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
