//! The criterion groups, one module each; `benches/benches/*.rs` hand them to criterion and
//! `tests/bodies.rs` runs every body once on `cloth-4`.
pub mod at_stable_dt;
pub mod baseline;
pub mod dt_limit;
pub mod position_based;
pub mod step;
