//! Shared set-up for the criterion benchmarks in `benches/benches/`.
//!
//! Run them with `cargo bench -p timestep-benches`; figures go to `docs/benchmarks.md`.
use timestep_integrators::{by_name, Stepper};
use timestep_model::State;
use timestep_scenes::{builtin, Scene};

/// A standard scene, panicking with the scene name if it cannot be built (benchmarks only).
pub fn scene(name: &str) -> Scene {
    builtin(name).unwrap_or_else(|e| panic!("scene {name}: {e}"))
}

/// A stepper for `method` on `scene` and a state after `warmup` steps of `dt`.
pub fn warmed_stepper(
    scene: &Scene,
    method: &str,
    dt: f64,
    warmup: usize,
) -> (Box<dyn Stepper>, State) {
    let integrator = by_name(method).unwrap_or_else(|e| panic!("{e}"));
    let mut stepper = integrator
        .init(&scene.system)
        .unwrap_or_else(|e| panic!("{method} on {}: {e}", scene.name));
    let mut state = scene.initial.clone();
    for _ in 0..warmup {
        stepper
            .step(&scene.system, &mut state, dt)
            .unwrap_or_else(|e| panic!("{method} warm-up: {e}"));
    }
    (stepper, state)
}
