//! Per-spring kernels over structure-of-arrays spring data, for time integration in
//! physics-based animation.
//!
//! [`SpringArrays`] holds a list of springs one field per array. The kernels (the damped
//! spring force, the XPBD and tether passes, projective dynamics' local step) read those
//! arrays and flat `3n` particle arrays (`x0, y0, z0, x1, ...`). Work is only ever split where
//! it is independent, so the thread count never changes a bit of a result.
#![warn(missing_docs)]

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

mod arrays;
mod colouring;
mod damped_force;
mod padded;
#[cfg(feature = "parallel")]
mod partition;
mod pd_local;
mod shared;
mod simd;
mod spring_damping;
mod spring_energy;
mod tethers;
mod xpbd_pass;

pub use arrays::SpringArrays;
pub use colouring::Colouring;
pub use damped_force::{
    damped_terms, gather_recomputing, scatter, DampedSpringKernel, SpringIncidence,
    PARALLEL_MIN_SPRINGS,
};
#[cfg(feature = "parallel")]
pub use partition::SpringPartition;
pub use pd_local::{PdSprings, PINNED};
pub use spring_damping::{add_damping_forces, add_damping_forces_plain};
pub use spring_energy::{potential_energy, potential_energy_plain};
pub use tethers::{Tethers, MAX_TETHERS_PER_PARTICLE, TETHER_SPLIT_MIN_PARTICLES};
pub use xpbd_pass::{XpbdConstraints, COINCIDENT, XPBD_SPLIT_MIN_CONSTRAINTS};
