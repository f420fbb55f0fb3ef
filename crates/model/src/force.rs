use crate::{DampedPair, JacobianSink, ModelError, Spring};

/// What a force is made of, for methods that treat parts of a scene in their own way (XPBD
/// and projective dynamics take springs as constraints and spring damping as their damping).
/// A force that answers [`ForceKind::Other`] is evaluated through [`Force::add_forces`] by
/// every method, so a user's force is always safe.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ForceKind {
    /// Exactly these Hookean springs, in the scene's order.
    Springs(Vec<Spring>),
    /// Exactly these dampers along particle pairs.
    Dampers(Vec<DampedPair>),
    /// Exactly these springs with these dampers on their pairs (a
    /// [`DampedSpringForce`](crate::DampedSpringForce): one damper per damped spring, in the
    /// springs' order).
    DampedSprings {
        /// The springs, in the scene's order.
        springs: Vec<Spring>,
        /// The dampers, each on the pair of one of `springs`.
        dampers: Vec<DampedPair>,
    },
    /// Exactly drag `f_i = -c v_i` on every free particle, coefficient `c` (kg/s).
    Drag {
        /// Coefficient (kg/s).
        c: f64,
    },
    /// Anything else (gravity, a user's force).
    Other,
}

/// What a force reads: positions, velocities, time and masses of all particles.
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a> {
    /// Positions (m), flat `3n`.
    pub x: &'a [f64],
    /// Velocities (m/s), flat `3n`.
    pub v: &'a [f64],
    /// Time (s).
    pub t: f64,
    /// Masses (kg), `n`; infinite for pinned particles.
    pub mass: &'a [f64],
}

/// A force acting on some particles: a small composable piece of a scene.
///
/// Contract for implementors: `add_jacobian` must report the same sequence of blocks and
/// pairs (same calls, same `(i, j)` in the same order) for every state of a given system, so
/// the sparse solver can reuse its pattern and slot map; report zero blocks rather than
/// skipping them.
pub trait Force: Send + Sync {
    /// Short name of the force kind ("spring", "gravity", ...).
    fn name(&self) -> &'static str;

    /// Check parameters and particle indices against a system of `n` particles.
    fn validate(&self, n: usize) -> Result<(), ModelError>;

    /// Check a configuration for degenerate geometry (e.g. coincident spring ends).
    fn validate_positions(&self, _x: &[f64]) -> Result<(), ModelError> {
        Ok(())
    }

    /// Add this force's contribution to `f` (N, flat `3n`).
    fn add_forces(&self, s: &Snapshot, f: &mut [f64]);

    /// Add this force's contribution to `f` and return its potential energy (J) at the same
    /// snapshot, in one pass where the force can (springs, gravity). Must give the same bits
    /// as `add_forces` followed by `potential_energy`, which is the default.
    fn add_forces_and_potential(&self, s: &Snapshot, f: &mut [f64]) -> f64 {
        self.add_forces(s, f);
        self.potential_energy(s)
    }

    /// Add this force's contribution to `f` as [`add_forces_and_potential`]
    /// (same bits for `f` and the energy), and return with its potential energy the power
    /// `F_damp . v` (W) of its velocity-dependent part at the same snapshot, summed in the
    /// same pass. The default: power 0 for a force that does not depend on velocity, `None`
    /// (not known: the caller computes it) for one that does.
    ///
    /// [`add_forces_and_potential`]: Force::add_forces_and_potential
    fn add_forces_potential_and_power(&self, s: &Snapshot, f: &mut [f64]) -> (f64, Option<f64>) {
        let u = self.add_forces_and_potential(s, f);
        (u, (!self.depends_on_velocity()).then_some(0.0))
    }
    /// Add the velocity-dependent part of this force (its damping) to `f` (N, flat `3n`), for
    /// the energy ledger's damping power. Default: all of [`add_forces`](Force::add_forces)
    /// for a force that [depends on velocity](Force::depends_on_velocity), nothing otherwise.
    fn add_damping_forces(&self, s: &Snapshot, f: &mut [f64]) {
        if self.depends_on_velocity() {
            self.add_forces(s, f);
        }
    }

    /// The Jacobian blocks of [`add_damping_forces`](Force::add_damping_forces)' part alone.
    /// Default: all of [`add_jacobian`](Force::add_jacobian) for a force that depends on
    /// velocity, nothing otherwise.
    fn add_damping_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        if self.depends_on_velocity() {
            self.add_jacobian(s, sink);
        }
    }

    /// Add the Jacobian blocks `dF/dx` and `dF/dv` (3x3 per particle pair) to `sink`.
    fn add_jacobian(&self, _s: &Snapshot, _sink: &mut dyn JacobianSink) {}

    /// Jacobian blocks made negative semidefinite where the exact ones are not (e.g. the
    /// transverse stiffness of a compressed spring), so `M - a D - b K` is positive definite.
    /// Must report the same sequence of blocks as `add_jacobian`. Default: the exact blocks.
    fn add_definite_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        self.add_jacobian(s, sink)
    }

    /// Rayleigh dissipation function `R(x, v)` (W) whose `-dR/dv` is this force's damping;
    /// 0 for forces without damping.
    fn dissipation(&self, _s: &Snapshot) -> f64 {
        0.0
    }

    /// True when this force is `-dU/dx - dR/dv` of its `potential_energy` and `dissipation`,
    /// so implicit solvers may use an incremental-potential merit. Default false.
    fn is_variational(&self) -> bool {
        false
    }

    /// Potential energy (J) of this force; 0 for forces without one (damping, drag).
    fn potential_energy(&self, _s: &Snapshot) -> f64 {
        0.0
    }

    /// True when the force cannot add energy (gravity, springs, damping, drag).
    fn is_passive(&self) -> bool {
        true
    }

    /// True when this force's `dF/dx` and `dF/dv` are symmetric matrices (so the implicit
    /// system can use Cholesky). The safe default is `false`.
    fn jacobian_is_symmetric(&self) -> bool {
        false
    }

    /// True when the force depends on velocities.
    fn depends_on_velocity(&self) -> bool {
        false
    }

    /// What this force is made of ([`ForceKind`]); `Other` unless the force is exactly springs,
    /// dampers, damped springs or drag.
    fn kind(&self) -> ForceKind {
        ForceKind::Other
    }

    /// Springs `(i, j, k)` this force contributes (for stability analysis); empty otherwise.
    fn spring_stiffnesses(&self) -> Vec<(usize, usize, f64)> {
        Vec::new()
    }

    /// Dampers `(i, j, c)` along springs this force contributes (for stability analysis).
    fn damper_coefficients(&self) -> Vec<(usize, usize, f64)> {
        Vec::new()
    }
}
