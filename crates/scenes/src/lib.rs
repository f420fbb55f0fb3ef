//! Standard particle scenes (oscillator, pendulum, chain, cloth) and a TOML scene-file format.
//!
//! A [`Scene`] is a ready-to-run [`timestep_model::System`] with its initial state, end time,
//! springs (in the order reports index them), the faces of its surface for rendering
//! (`cloth-N`, a file's `[[faces]]`) and, where one exists, a closed-form [`KnownAnswer`]. Scenes come from [`builtin`] names, the [`chain`] and [`cloth`]
//! generators, or scene files ([`load`], [`load_file`], [`from_toml_str`]); the definitions
//! and the file format are in `docs/scenes.md`.
//!
//! ```
//! use timestep_scenes::{builtin, KnownAnswer};
//! let scene = builtin("oscillator").unwrap();
//! assert_eq!(scene.t_end, 10.0);
//! let answer = scene.known_answer.unwrap();
//! assert_eq!(answer, KnownAnswer::Oscillator);
//! assert_eq!(answer.positions(0.0), scene.initial.x);
//!
//! let cloth = builtin("cloth-16").unwrap();
//! assert_eq!(cloth.particle_count(), 256);
//! assert!(cloth.energy_scale() > 0.0);
//! ```
#![warn(missing_docs)]

mod error;
mod file;
mod generators;
mod scene;

pub use error::SceneError;
pub use file::{from_toml_str, load, load_file};
pub use generators::{
    builtin, builtin_names, chain, cloth, estimate_bytes, GeneratorOverrides, MEMORY_LIMIT_BYTES,
    STANDARD_GRAVITY,
};
pub use scene::{ForceSpec, KnownAnswer, Scene};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
