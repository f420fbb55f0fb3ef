use crate::method::check_step;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};

/// Velocity Verlet (kick-drift-kick): `v+ = v + dt/2 a`, `x' = x + dt v+`, `v' = v+ + dt/2 a(x', v+)`.
///
/// With position-only forces the closing acceleration is reused as the next step's opening
/// one (one evaluation per step). With velocity-dependent forces the opening acceleration
/// is evaluated afresh and the closing kick uses the half-step velocity `v+`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VelocityVerlet;

struct VelocityVerletStepper {
    a: Vec<f64>,
    /// Positions and time at which `a` is valid (bitwise), if it is.
    cached_x: Vec<f64>,
    cached_t: f64,
    cache_valid: bool,
    evals: u64,
}

impl Integrator for VelocityVerlet {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: "velocity-verlet",
            order: 2,
            kind: MethodKind::Symplectic,
            description:
                "kick-drift-kick leapfrog: one evaluation per step, order 2, stable for w dt < 2",
            first_order_form: false,
        }
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        Ok(Box::new(VelocityVerletStepper {
            a: vec![0.0; system.dof()],
            cached_x: vec![0.0; system.dof()],
            cached_t: f64::NAN,
            cache_valid: false,
            evals: 0,
        }))
    }
}

impl Stepper for VelocityVerletStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, dt)?;
        let reuse = self.cache_valid
            && !system.depends_on_velocity()
            && self.cached_t == state.t
            && self.cached_x == state.x;
        if !reuse {
            system.accelerations_at(&state.x, &state.v, state.t, &mut self.a);
            self.evals += 1;
        }
        for ((x, v), a) in state.x.iter_mut().zip(state.v.iter_mut()).zip(&self.a) {
            *v += 0.5 * dt * a;
            *x += dt * *v;
        }
        state.t += dt;
        system.accelerations_at(&state.x, &state.v, state.t, &mut self.a);
        self.evals += 1;
        for (v, a) in state.v.iter_mut().zip(&self.a) {
            *v += 0.5 * dt * a;
        }
        self.cached_x.copy_from_slice(&state.x);
        self.cached_t = state.t;
        self.cache_valid = true;
        Ok(StepReport::default())
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            ..EvalStats::default()
        }
    }

    fn reset(&mut self) {
        self.cache_valid = false;
    }
}
