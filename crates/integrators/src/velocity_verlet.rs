use crate::method::check_step;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};

/// Velocity Verlet (kick-drift-kick): `v+ = v + dt/2 a`, `x' = x + dt v+`,
/// `v' = v+ + dt/2 a(x', v~)` with the predicted velocity `v~ = v + dt a(x, v)`.
///
/// With position-only forces `a(x', v~) = a(x')`: the closing acceleration is reused as the
/// next step's opening one (one evaluation per step) and the method is the symplectic
/// leapfrog. With velocity-dependent forces the opening acceleration is evaluated afresh
/// (two evaluations per step); the Euler-predicted `v~` is within `O(dt^2)` of `v'`, so the
/// closing kick errs by `O(dt^3)` and the method stays second order (`docs/methods.md`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VelocityVerlet;

struct VelocityVerletStepper {
    a: Vec<f64>,
    /// The predicted end-of-step velocity `v + dt a(x, v)` (velocity-dependent forces only).
    v_pred: Vec<f64>,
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
                "kick-drift-kick leapfrog: one evaluation per step (two with damping), order 2, stable for w dt < 2",
            first_order_form: false,
        }
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        Ok(Box::new(VelocityVerletStepper {
            a: vec![0.0; system.dof()],
            v_pred: vec![0.0; system.dof()],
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
        let damped = system.depends_on_velocity();
        let reuse =
            self.cache_valid && !damped && self.cached_t == state.t && self.cached_x == state.x;
        if !reuse {
            system.accelerations_at(&state.x, &state.v, state.t, &mut self.a);
            self.evals += 1;
        }
        if damped {
            for ((vp, v), a) in self.v_pred.iter_mut().zip(&state.v).zip(&self.a) {
                *vp = v + dt * a;
            }
        }
        for ((x, v), a) in state.x.iter_mut().zip(state.v.iter_mut()).zip(&self.a) {
            *v += 0.5 * dt * a;
            *x += dt * *v;
        }
        state.t += dt;
        // Without velocity-dependent forces the velocity argument is ignored; `v+` then
        // keeps the position-only path free of the prediction's extra pass.
        let v_close = if damped { &self.v_pred } else { &state.v };
        system.accelerations_at(&state.x, v_close, state.t, &mut self.a);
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
