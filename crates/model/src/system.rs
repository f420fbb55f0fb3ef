use crate::{Force, JacobianSink, ModelError, Particles, Snapshot, State};

/// Particles plus the forces a scene lists; it pays only for the forces it holds.
pub struct System {
    particles: Particles,
    forces: Vec<Box<dyn Force>>,
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("particles", &self.particles.len())
            .field(
                "forces",
                &self.forces.iter().map(|x| x.name()).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl System {
    /// A system of these particles with no forces yet.
    pub fn new(particles: Particles) -> Self {
        Self {
            particles,
            forces: Vec::new(),
        }
    }

    /// Add a force after checking its parameters and indices.
    pub fn add_force(&mut self, force: impl Force + 'static) -> Result<(), ModelError> {
        self.add_boxed_force(Box::new(force))
    }

    /// Add a boxed force after checking its parameters and indices.
    pub fn add_boxed_force(&mut self, force: Box<dyn Force>) -> Result<(), ModelError> {
        force.validate(self.particles.len())?;
        self.forces.push(force);
        Ok(())
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// The forces, in the order they were added.
    pub fn force_list(&self) -> &[Box<dyn Force>] {
        &self.forces
    }

    /// Number of particles.
    pub fn particle_count(&self) -> usize {
        self.particles.len()
    }

    /// Number of coordinates, `3n`.
    pub fn dof(&self) -> usize {
        3 * self.particles.len()
    }

    /// True when no force can add energy, so a rise in energy means the integrator is unstable.
    pub fn is_passive(&self) -> bool {
        self.forces.iter().all(|f| f.is_passive())
    }

    /// True when every force reports symmetric Jacobian blocks.
    pub fn jacobian_is_symmetric(&self) -> bool {
        self.forces.iter().all(|f| f.jacobian_is_symmetric())
    }

    /// True when some force depends on velocities.
    pub fn depends_on_velocity(&self) -> bool {
        self.forces.iter().any(|f| f.depends_on_velocity())
    }

    /// A snapshot of `state` for force evaluation.
    pub fn snapshot<'a>(&'a self, state: &'a State) -> Snapshot<'a> {
        Snapshot {
            x: &state.x,
            v: &state.v,
            t: state.t,
            mass: self.particles.masses(),
        }
    }

    /// A snapshot of raw positions and velocities at time `t`.
    pub fn snapshot_of<'a>(&'a self, x: &'a [f64], v: &'a [f64], t: f64) -> Snapshot<'a> {
        Snapshot {
            x,
            v,
            t,
            mass: self.particles.masses(),
        }
    }

    /// Check that `state` fits this system: sizes, finite values, pinned particles at rest,
    /// and no degenerate geometry (e.g. coincident ends of a spring with rest length > 0).
    pub fn validate_state(&self, state: &State) -> Result<(), ModelError> {
        let dof = self.dof();
        for (what, a) in [("positions", &state.x), ("velocities", &state.v)] {
            if a.len() != dof {
                return Err(ModelError::DimensionMismatch {
                    what,
                    expected: dof,
                    found: a.len(),
                });
            }
            if let Some((index, &value)) = a.iter().enumerate().find(|(_, a)| !a.is_finite()) {
                return Err(ModelError::NonFinite { what, index, value });
            }
        }
        if !state.t.is_finite() {
            return Err(ModelError::NonFinite {
                what: "time",
                index: 0,
                value: state.t,
            });
        }
        for i in 0..self.particles.len() {
            if self.particles.is_pinned(i) && state.velocity(i).iter().any(|&c| c != 0.0) {
                return Err(ModelError::PinnedVelocity { index: i });
            }
        }
        for f in &self.forces {
            f.validate_positions(&state.x)?;
        }
        Ok(())
    }

    /// Total force at raw `(x, v, t)` into `f` (overwritten), N, flat `3n`.
    pub fn forces_at(&self, x: &[f64], v: &[f64], t: f64, f: &mut [f64]) {
        f.fill(0.0);
        let s = self.snapshot_of(x, v, t);
        for force in &self.forces {
            force.add_forces(&s, f);
        }
    }

    /// Total force on `state` into `f` (overwritten).
    pub fn forces(&self, state: &State, f: &mut [f64]) {
        self.forces_at(&state.x, &state.v, state.t, f);
    }

    /// Total force at raw `(x, v, t)` into `f` (overwritten), and the potential energy (J)
    /// there, in one pass over the forces. The energy has the bits of
    /// [`potential_energy_at`](Self::potential_energy_at), the forces those of
    /// [`forces_at`](Self::forces_at).
    pub fn forces_and_potential_at(&self, x: &[f64], v: &[f64], t: f64, f: &mut [f64]) -> f64 {
        f.fill(0.0);
        let s = self.snapshot_of(x, v, t);
        let mut u = 0.0;
        for force in &self.forces {
            u += force.add_forces_and_potential(&s, f);
        }
        u
    }

    /// [`forces_and_potential_at`](Self::forces_and_potential_at) (same bits for `f` and the
    /// energy), and the damping power `P = F_damp . v` (W) at `(x, v, t)` from the same pass:
    /// `None` when some velocity-dependent force does not report its power.
    pub fn forces_potential_and_damping_power_at(
        &self,
        x: &[f64],
        v: &[f64],
        t: f64,
        f: &mut [f64],
    ) -> (f64, Option<f64>) {
        f.fill(0.0);
        let s = self.snapshot_of(x, v, t);
        let mut u = 0.0;
        let mut power = Some(0.0);
        for force in &self.forces {
            let (du, dp) = force.add_forces_potential_and_power(&s, f);
            u += du;
            power = power.zip(dp).map(|(p, dp)| p + dp);
        }
        (u, power)
    }

    /// Accelerations `M^-1 F` at raw `(x, v, t)` into `a` (overwritten); 0 on pinned particles.
    pub fn accelerations_at(&self, x: &[f64], v: &[f64], t: f64, a: &mut [f64]) {
        self.forces_at(x, v, t, a);
        self.apply_inverse_mass(a);
    }

    /// Accelerations into `a` as [`accelerations_at`](Self::accelerations_at), and the
    /// potential energy (J) at `(x, v, t)`, in one pass over the forces.
    pub fn accelerations_and_potential_at(
        &self,
        x: &[f64],
        v: &[f64],
        t: f64,
        a: &mut [f64],
    ) -> f64 {
        let u = self.forces_and_potential_at(x, v, t, a);
        self.apply_inverse_mass(a);
        u
    }

    /// Forces to accelerations in place: `a_i *= 1 / m_i` (0 on pinned particles).
    fn apply_inverse_mass(&self, a: &mut [f64]) {
        for (i, &w) in self.particles.inverse_masses().iter().enumerate() {
            for k in 0..3 {
                a[3 * i + k] *= w;
            }
        }
    }

    /// All forces' Jacobian blocks at raw `(x, v, t)`, in a fixed order.
    pub fn jacobian_at(&self, x: &[f64], v: &[f64], t: f64, sink: &mut dyn JacobianSink) {
        let s = self.snapshot_of(x, v, t);
        for force in &self.forces {
            force.add_jacobian(&s, sink);
        }
    }

    /// The negative-semidefinite approximations of the Jacobian blocks (same sequence as
    /// [`jacobian_at`](Self::jacobian_at)); see [`Force::add_definite_jacobian`].
    pub fn definite_jacobian_at(&self, x: &[f64], v: &[f64], t: f64, sink: &mut dyn JacobianSink) {
        let s = self.snapshot_of(x, v, t);
        for force in &self.forces {
            force.add_definite_jacobian(&s, sink);
        }
    }

    /// True when every force derives from its potential and dissipation functions.
    pub fn is_variational(&self) -> bool {
        self.forces.iter().all(|f| f.is_variational())
    }

    /// Potential energy (J) at raw `(x, v, t)`, summed over the forces in order.
    pub fn potential_energy_at(&self, x: &[f64], v: &[f64], t: f64) -> f64 {
        let s = self.snapshot_of(x, v, t);
        let mut u = 0.0;
        for force in &self.forces {
            u += force.potential_energy(&s);
        }
        u
    }

    /// Rayleigh dissipation (W) at raw `(x, v, t)`, summed over the forces.
    pub fn dissipation_at(&self, x: &[f64], v: &[f64], t: f64) -> f64 {
        let s = self.snapshot_of(x, v, t);
        self.forces.iter().map(|f| f.dissipation(&s)).sum()
    }

    /// Kinetic energy (J) of the free particles.
    pub fn kinetic_energy(&self, state: &State) -> f64 {
        let mut e = 0.0;
        for (i, &m) in self.particles.masses().iter().enumerate() {
            if m.is_finite() {
                let v = state.velocity(i);
                e += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            }
        }
        e
    }

    /// Potential energy (J) summed over the forces that have one.
    pub fn potential_energy(&self, state: &State) -> f64 {
        self.potential_energy_at(&state.x, &state.v, state.t)
    }

    /// Kinetic plus potential energy (J).
    pub fn total_energy(&self, state: &State) -> f64 {
        self.kinetic_energy(state) + self.potential_energy(state)
    }

    /// Total linear momentum (kg m/s) of the free particles.
    pub fn momentum(&self, state: &State) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (i, &m) in self.particles.masses().iter().enumerate() {
            if m.is_finite() {
                let v = state.velocity(i);
                for k in 0..3 {
                    p[k] += m * v[k];
                }
            }
        }
        p
    }
}
