//! Shared set-up for the criterion benchmarks in `benches/benches/`.
//!
//! Run them with `cargo bench -p timestep-benches`; figures go to `docs/benchmarks.md`.
#![warn(missing_docs)]
pub mod case;
pub mod groups;
pub mod harness;
pub mod plain_loop;
pub mod scene_size;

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

/// Steps timed per restart: every `RESTART` steps the state goes back to the warm start
/// (outside the timing), so a run never drifts past where the method is stable.
pub const RESTART: usize = 50;

/// Time `iters` steps of `stepper` for criterion's `iter_custom`, restarting from `start`
/// every [`RESTART`] steps (the restart, and the history it drops, is not timed).
pub fn time_steps(
    stepper: &mut dyn Stepper,
    system: &timestep_model::System,
    start: &State,
    state: &mut State,
    taken: &mut usize,
    dt: f64,
    iters: u64,
) -> std::time::Duration {
    let mut total = std::time::Duration::ZERO;
    for _ in 0..iters {
        if taken.is_multiple_of(RESTART) {
            state.clone_from(start);
            stepper.reset();
        }
        let t0 = std::time::Instant::now();
        stepper
            .step(system, state, dt)
            .unwrap_or_else(|e| panic!("benchmark step failed: {e}"));
        total += t0.elapsed();
        *taken += 1;
    }
    total
}
