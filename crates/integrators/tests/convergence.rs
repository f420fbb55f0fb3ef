//! Observed order of every explicit method on `oscillator`, within 0.1 of theory.
mod common;
use common::*;
use timestep_integrators::by_name;

fn order_of(name: &str) -> f64 {
    let method = by_name(name).unwrap();
    let dts: Vec<f64> = (4..=8).map(|p| 2f64.powi(-p)).collect();
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| oscillator_error(&run_oscillator(method.as_ref(), dt, 10.0).0))
        .collect();
    observed_order(&dts, &errors)
}

#[test]
fn observed_orders_match_theory() {
    for (name, order) in [
        ("forward-euler", 1.0),
        ("symplectic-euler", 1.0),
        ("heun", 2.0),
        ("midpoint", 2.0),
        ("velocity-verlet", 2.0),
        ("rk4", 4.0),
        ("backward-euler", 1.0),
        ("linearized-backward-euler", 1.0),
        ("implicit-midpoint", 2.0),
        ("bdf2", 2.0),
    ] {
        let observed = order_of(name);
        assert!(
            (observed - order).abs() < 0.1,
            "{name}: observed order {observed}, expected {order}"
        );
        assert_eq!(by_name(name).unwrap().order() as f64, order);
    }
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
