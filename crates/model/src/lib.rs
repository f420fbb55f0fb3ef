//! Particle state and composable forces for time integration in physics-based animation.
//!
//! Newton's law for `n` particles, `x'' = M^-1 F(x, v, t)`, with `x, v` stored as flat
//! arrays of `3n` numbers and a diagonal mass matrix `M` (pinned particles have infinite
//! mass, inverse mass 0). A [`System`] is the particles plus the forces a scene lists; each
//! [`Force`] adds its forces, its Jacobian blocks `dF/dx` and `dF/dv`, and its potential energy.
//!
//! ```
//! use timestep_model::{Particles, State, System, SpringForce, Spring, Gravity};
//! // Particle 0 pinned at the origin, particle 1 of 1 kg hanging on a spring.
//! let particles = Particles::new(vec![1.0, 1.0], &[0]).unwrap();
//! let mut system = System::new(particles);
//! system.add_force(SpringForce::new(vec![Spring::new(0, 1, 100.0, 1.0)])).unwrap();
//! system.add_force(Gravity::standard()).unwrap();
//! let state = State::at_rest(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
//! let mut f = vec![0.0; 6];
//! system.forces(&state, &mut f);
//! assert!((f[4] + 9.81).abs() < 1e-12); // the spring is at rest length: only weight acts
//! ```
#![warn(missing_docs)]

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

mod error;
mod force;
pub mod forces;
mod jacobian;
mod jacobian_check;
mod particles;
mod state;
mod system;

pub use error::ModelError;
pub use force::{Force, ForceKind, Snapshot};
pub use forces::{
    DampedPair, DampedSpring, DampedSpringForce, Drag, Gravity, Spring, SpringDamping, SpringForce,
};
pub use jacobian::{DenseJacobian, JacobianSink, Wrt};
pub use jacobian_check::{check_force_jacobian, JacobianCheck};
pub use nalgebra::{Matrix3, Vector3};
pub use particles::Particles;
pub use state::State;
pub use system::System;
