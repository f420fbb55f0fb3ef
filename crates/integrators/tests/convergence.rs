//! Observed order of every method on `oscillator` and on `damped-oscillator` (drag: a force
//! that depends on velocity), within 0.1 of the order the registry (`timestep methods`) lists.
mod common;
use common::*;
use timestep_integrators::{by_name, registry, Integrator};
use timestep_scenes::builtin;

/// Least-squares order over dt = 2^-4 ... 2^-8 s of the position error at `t_end` against the
/// scene's known answer.
fn order_on(scene_name: &str, method: &dyn Integrator) -> f64 {
    let scene = builtin(scene_name).unwrap();
    let answer = scene.known_answer.expect("scene with a known answer");
    let dts: Vec<f64> = (4..=8).map(|p| 2f64.powi(-p)).collect();
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| {
            let (state, summary) = run_scene(&scene, method, dt);
            assert!(!summary.diverged(), "{} diverged at dt {dt}", scene_name);
            assert_eq!(state.t, scene.t_end);
            let exact = answer.positions(state.t);
            state
                .x
                .iter()
                .zip(&exact)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    observed_order(&dts, &errors)
}

fn assert_orders_on(scene_name: &str) {
    for method in registry() {
        let info = method.info();
        let observed = order_on(scene_name, method.as_ref());
        assert!(
            (observed - info.order as f64).abs() < 0.1,
            "{} on {scene_name}: observed order {observed}, listed {}",
            info.name,
            info.order
        );
    }
}

#[test]
fn observed_orders_match_the_listed_order_on_the_oscillator() {
    assert_orders_on("oscillator");
}

#[test]
fn observed_orders_match_the_listed_order_on_the_damped_oscillator() {
    assert_orders_on("damped-oscillator");
}

#[test]
fn the_listed_orders_are_the_textbook_ones() {
    for (name, order) in [
        ("forward-euler", 1),
        ("symplectic-euler", 1),
        ("heun", 2),
        ("midpoint", 2),
        ("velocity-verlet", 2),
        ("rk4", 4),
        ("backward-euler", 1),
        ("linearized-backward-euler", 1),
        ("implicit-midpoint", 2),
        ("bdf2", 2),
        ("xpbd", 1),
        ("projective-dynamics", 1),
    ] {
        assert_eq!(by_name(name).unwrap().order(), order, "{name}");
    }
    assert_eq!(registry().len(), 12);
}

#[test]
fn the_last_step_lands_exactly_on_t_end() {
    let method = by_name("rk4").unwrap();
    let (state, summary) = run_oscillator(method.as_ref(), 0.3, 1.0);
    assert_eq!(summary.steps, 4);
    assert_eq!(state.t, 1.0);
    // The shortened last step (0.1 s) keeps RK4's accuracy: error ~ dt^4.
    assert!(oscillator_error(&state) < 1e-3);
}
