//! Integration tests of timestep-scenes, one binary; each module says what it covers.

/// Builtin scene definitions and counts (docs/scenes.md).
mod definitions;
/// Bad inputs: each gives its error variant naming the field.
mod errors;
/// Shipped scene files and the explicit file form.
mod files;
/// Random and mutated TOML: never a panic.
mod fuzz;
/// Closed-form answers of the oscillators.
mod known_answers;
/// Shared helpers.
mod util;
