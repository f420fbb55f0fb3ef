//! Implicit methods on `oscillator`: exact energy factors, conservation, unconditional stability.
mod common;
use common::*;
use timestep_integrators::by_name;

#[test]
fn backward_euler_energy_shrinks_by_one_over_one_plus_w_dt_squared() {
    for (k, dt) in [(1.0, 0.1), (4.0, 0.3), (100.0, 0.5)] {
        // w dt up to 5; at w dt = 1000, x' = x + dt v' cancels to 1e-6 of x and rounding
        // alone exceeds 1e-10 relative (boundedness there is tested below).
        let (system, mut state) = oscillator(k, 0.0, 1.0);
        let wdt2 = k * dt * dt;
        let mut stepper = by_name("backward-euler").unwrap().init(&system).unwrap();
        let mut e = system.total_energy(&state);
        for _ in 0..20 {
            stepper.step(&system, &mut state, dt).unwrap();
            let e_next = system.total_energy(&state);
            if e_next < 1e-200 {
                break;
            }
            let ratio = e_next / e;
            let expected = 1.0 / (1.0 + wdt2);
            assert!(
                ((ratio - expected) / expected).abs() < 1e-10,
                "k {k} dt {dt}: {ratio} vs {expected}"
            );
            e = e_next;
        }
        assert!(state.is_finite());
    }
}

#[test]
fn implicit_midpoint_conserves_the_oscillators_energy() {
    for dt in [0.1, 1.0, 10.0] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name("implicit-midpoint").unwrap().init(&system).unwrap();
        for _ in 0..1000 {
            stepper.step(&system, &mut state, dt).unwrap();
            let e = system.total_energy(&state);
            assert!(((e - 0.5) / 0.5).abs() < 1e-10, "dt {dt}: energy {e}");
        }
    }
}

#[test]
fn implicit_methods_stay_bounded_at_huge_w_dt() {
    for name in [
        "backward-euler",
        "linearized-backward-euler",
        "implicit-midpoint",
        "bdf2",
    ] {
        let (system, mut state) = oscillator(1e6, 0.0, 1.0); // w dt = 1000
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        let e0 = system.total_energy(&state);
        for _ in 0..200 {
            stepper.step(&system, &mut state, 1.0).unwrap();
            assert!(
                system.total_energy(&state) <= e0 * (1.0 + 1e-9),
                "{name} gained energy"
            );
        }
    }
}

#[test]
fn bdf2_is_exact_after_its_start_on_a_constant_force() {
    // Under gravity alone x(t) = x0 + g t^2 / 2: BDF2 with exact history reproduces it,
    // backward Euler's start step does not; the error after the start stays constant.
    use timestep_model::{Gravity, Particles, State, System};
    let mut system = System::new(Particles::new(vec![2.0], &[]).unwrap());
    system.add_force(Gravity::standard()).unwrap();
    let mut state = State::at_rest(vec![0.0; 3]).unwrap();
    let mut stepper = by_name("bdf2").unwrap().init(&system).unwrap();
    let dt = 0.1;
    stepper.step(&system, &mut state, dt).unwrap();
    let start_error = state.x[1] - (-0.5 * 9.81 * dt * dt);
    for k in 2..=20 {
        stepper.step(&system, &mut state, dt).unwrap();
        let t = k as f64 * dt;
        let err = state.x[1] - (-0.5 * 9.81 * t * t);
        // BDF2 is exact on quadratics: the start error propagates as a constant offset
        // plus a geometric transient (root 1/3), no growth.
        assert!(
            err.abs() <= 2.0 * start_error.abs() + 1e-12,
            "step {k}: {err}"
        );
        assert!((state.v[1] + 9.81 * t).abs() < 1.0 * dt * 9.81);
    }
}

#[test]
fn bdf2_with_given_history_takes_a_true_two_step_step() {
    // From exact history on the oscillator, one BDF2 step has local error O(dt^3);
    // a backward Euler start step only O(dt^2).
    let dt = 0.01;
    let (system, _) = oscillator(1.0, 0.0, 1.0);
    let exact = |t: f64| timestep_model::State {
        x: vec![0.0, 0.0, 0.0, t.cos(), 0.0, 0.0],
        v: vec![0.0, 0.0, 0.0, -t.sin(), 0.0, 0.0],
        t,
    };
    let mut stepper = by_name("bdf2").unwrap().init(&system).unwrap();
    assert_eq!(stepper.history_len(), 1);
    assert!(stepper.set_previous(&exact(0.0), dt));
    let mut state = exact(dt);
    stepper.step(&system, &mut state, dt).unwrap();
    let two_step_error = (state.x[3] - (2.0 * dt).cos()).abs();
    let mut fresh = by_name("bdf2").unwrap().init(&system).unwrap();
    let mut state = exact(dt);
    fresh.step(&system, &mut state, dt).unwrap();
    let start_error = (state.x[3] - (2.0 * dt).cos()).abs();
    assert!(
        two_step_error < 1e-6 && start_error > 1e-5,
        "{two_step_error} vs {start_error}"
    );
    assert!(!by_name("rk4")
        .unwrap()
        .init(&system)
        .unwrap()
        .set_previous(&exact(0.0), dt));
}
