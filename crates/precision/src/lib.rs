//! Work-precision of the timestep integrators: how much wall time each method needs for a
//! given accuracy. A converged rk4 reference per scene (cached by the scene's content), the
//! error metric (max over particles of the position error at `t_end`, metres), dt sweeps that
//! start at each method's measured stable dt, the cheapest method per error level, and the
//! charts. Method and definitions: `docs/benchmarks.md` (section Work-precision).
#![warn(missing_docs)]

mod error;
mod reference;
mod run;
mod scene_hash;

pub use error::{PrecisionError, RunFailure};
pub use reference::{
    cache_path, energy_error, max_particle_distance, position_error, Reference, ReferenceOptions,
    REFERENCE_METHOD, RESOLVED_FACTOR,
};
pub use run::{run_once, run_options, RunOutcome};
pub use scene_hash::scene_hash;
