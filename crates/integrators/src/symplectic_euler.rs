use crate::method::{check_step, check_step_into};
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepIntoReport,
    StepReport, Stepper,
};
use timestep_model::{State, System};

/// Symplectic (semi-implicit) Euler: `v' = v + dt a(x, v, t)`, then `x' = x + dt v'`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SymplecticEuler;

struct SymplecticEulerStepper {
    /// Forces (N), flat `3n`; the update multiplies by the inverse mass, so there is no
    /// separate pass turning them into accelerations.
    f: Vec<f64>,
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
            f: vec![0.0; system.dof()],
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
        let (potential, power) =
            system.forces_potential_and_damping_power_at(&state.x, &state.v, state.t, &mut self.f);
        self.evals += 1;
        let inverse = system.particles().inverse_masses();
        let xv = state.x.chunks_exact_mut(3).zip(state.v.chunks_exact_mut(3));
        for ((x, v), (f, &w)) in xv.zip(self.f.chunks_exact(3).zip(inverse)) {
            for c in 0..3 {
                // a = f / m as `System::accelerations_at` rounds it: f * (1 / m).
                v[c] += dt * (f[c] * w);
                x[c] += dt * v[c];
            }
        }
        state.t += dt;
        Ok(StepReport {
            start_potential_energy: Some(potential),
            start_damping_power: power,
            ..StepReport::default()
        })
    }

    /// The step of [`step`](Stepper::step) written into `to`, with the kinetic energy of
    /// `from` and the finiteness of `to` measured in the same update loop (one pass over
    /// the particles: no rollback copy, no finiteness or energy pass in `simulate`).
    fn step_into(
        &mut self,
        system: &System,
        from: &State,
        to: &mut State,
        dt: f64,
    ) -> Result<StepIntoReport, StepError> {
        check_step_into(system, from, to, dt)?;
        let (potential, power) =
            system.forces_potential_and_damping_power_at(&from.x, &from.v, from.t, &mut self.f);
        self.evals += 1;
        let particles = system.particles();
        let per_particle = particles.masses().iter().zip(particles.inverse_masses());
        let old = from.x.chunks_exact(3).zip(from.v.chunks_exact(3));
        let new = to.x.chunks_exact_mut(3).zip(to.v.chunks_exact_mut(3));
        // `probe` sums `a * 0` over every new value: 0 while all are finite, NaN from the
        // first inf or NaN on (inf * 0 = NaN), with one add per particle on its chain.
        let (mut kinetic, mut probe) = (0.0, 0.0);
        for (((xo, vo), (xn, vn)), (f, (&m, &w))) in
            old.zip(new).zip(self.f.chunks_exact(3).zip(per_particle))
        {
            // `System::kinetic_energy`'s sum, term for term: free particles only.
            if m.is_finite() {
                kinetic += 0.5 * m * (vo[0] * vo[0] + vo[1] * vo[1] + vo[2] * vo[2]);
            }
            let mut zeros = [0.0; 3];
            for c in 0..3 {
                let v = vo[c] + dt * (f[c] * w);
                let x = xo[c] + dt * v;
                vn[c] = v;
                xn[c] = x;
                zeros[c] = v * 0.0 + x * 0.0;
            }
            probe += (zeros[0] + zeros[1]) + zeros[2];
        }
        let finite = probe == 0.0;
        to.t = from.t + dt;
        Ok(StepIntoReport {
            report: StepReport {
                start_potential_energy: Some(potential),
                start_damping_power: power,
                ..StepReport::default()
            },
            start_kinetic_energy: Some(kinetic),
            end_finite: Some(finite),
        })
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            ..EvalStats::default()
        }
    }
}
