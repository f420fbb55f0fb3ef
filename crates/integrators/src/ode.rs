use timestep_model::System;

/// A first-order system `y' = f(t, y)`: what forward Euler and Runge-Kutta methods step.
pub trait OdeSystem {
    /// Length of `y`.
    fn dim(&self) -> usize;
    /// Write `f(t, y)` into `dydt`.
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]);

    /// Write `f(t, y)` into `dydt` and return the potential energy (J) at `(t, y)` when the
    /// system has one and computes it in the same pass (particle systems); default `None`.
    fn rhs_and_potential(&self, t: f64, y: &[f64], dydt: &mut [f64]) -> Option<f64> {
        self.rhs(t, y, dydt);
        None
    }
}

/// A particle system as a first-order system: `y = (x, v)`, `y' = (v, M^-1 F(x, v, t))`.
#[derive(Debug, Clone, Copy)]
pub struct ParticleOde<'a> {
    /// The particle system.
    pub system: &'a System,
}

impl OdeSystem for ParticleOde<'_> {
    fn dim(&self) -> usize {
        2 * self.system.dof()
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.system.dof();
        let (x, v) = y.split_at(n);
        let (dx, dv) = dydt.split_at_mut(n);
        dx.copy_from_slice(v);
        self.system.accelerations_at(x, v, t, dv);
    }

    fn rhs_and_potential(&self, t: f64, y: &[f64], dydt: &mut [f64]) -> Option<f64> {
        let n = self.system.dof();
        let (x, v) = y.split_at(n);
        let (dx, dv) = dydt.split_at_mut(n);
        dx.copy_from_slice(v);
        Some(self.system.accelerations_and_potential_at(x, v, t, dv))
    }
}
