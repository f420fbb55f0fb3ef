use crate::method::check_step;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};

/// Symplectic (semi-implicit) Euler: `v' = v + dt a(x, v, t)`, then `x' = x + dt v'`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SymplecticEuler;

struct SymplecticEulerStepper {
    a: Vec<f64>,
    evals: u64,
}

impl Integrator for SymplecticEuler {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: "symplectic-euler",
            order: 1,
            kind: MethodKind::Symplectic,
            description:
                "v first, then x with the new v: one evaluation, order 1, stable for w dt < 2",
            first_order_form: false,
        }
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        Ok(Box::new(SymplecticEulerStepper {
            a: vec![0.0; system.dof()],
            evals: 0,
        }))
    }
}

impl Stepper for SymplecticEulerStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, dt)?;
        let potential =
            system.accelerations_and_potential_at(&state.x, &state.v, state.t, &mut self.a);
        self.evals += 1;
        for ((x, v), a) in state.x.iter_mut().zip(state.v.iter_mut()).zip(&self.a) {
            *v += dt * a;
            *x += dt * *v;
        }
        state.t += dt;
        Ok(StepReport {
            start_potential_energy: Some(potential),
            ..StepReport::default()
        })
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            ..EvalStats::default()
        }
    }
}
