//! Energy behaviour on `oscillator`: exact growth of forward Euler, no drift for symplectic methods.
mod common;
use common::*;
use timestep_integrators::{by_name, simulate, RunOptions};

#[test]
fn forward_euler_energy_grows_by_exactly_one_plus_w_dt_squared_per_step() {
    let (system, mut state) = oscillator(4.0, 0.0, 1.0); // w = 2
    let dt = 0.05;
    let growth = 1.0 + (2.0 * dt) * (2.0 * dt);
    let mut stepper = by_name("forward-euler").unwrap().init(&system).unwrap();
    let mut e = system.total_energy(&state);
    for _ in 0..200 {
        stepper.step(&system, &mut state, dt).unwrap();
        let e_next = system.total_energy(&state);
        assert!(
            ((e_next / e) - growth).abs() < 1e-12 * growth,
            "ratio {}",
            e_next / e
        );
        e = e_next;
    }
}

#[test]
fn symplectic_methods_keep_energy_bounded_where_forward_euler_diverges() {
    let dt = 0.5; // w dt = 0.5
    for name in ["symplectic-euler", "velocity-verlet"] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        let opts = RunOptions {
            dt,
            t_end: 1e5 * dt,
            energy_scale: Some(0.5),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let mut worst = 0.0f64;
        let summary = simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, s| {
            worst = worst.max((system.total_energy(s) - 0.5).abs());
        })
        .unwrap();
        assert_eq!(summary.steps, 100_000);
        assert!(!summary.diverged(), "{name} flagged diverged");
        // Symplectic Euler conserves H = E -+ (dt/2) w^2 x v exactly on this oscillator
        // (velocity Verlet a closer shadow of E), and |w x v| <= E, so
        // |E - E0| <= (w dt / 2) E0 / (1 - w dt / 2) = 1/6 J here: a bound, not a drift.
        let bound = (0.5 * dt / 2.0) / (1.0 - dt / 2.0);
        assert!(
            worst <= bound * (1.0 + 1e-9),
            "{name}: energy error {worst} > {bound}"
        );
    }
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let mut stepper = by_name("forward-euler").unwrap().init(&system).unwrap();
    let opts = RunOptions {
        dt,
        t_end: 1e5 * dt,
        energy_scale: Some(0.5),
        max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
    };
    let summary = simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, _| {}).unwrap();
    assert!(summary.diverged(), "forward Euler not flagged");
    // E grows by 1.25 per step: 10 * 0.5 J above 0.5 J is passed at step ceil(ln 11 / ln 1.25) = 11.
    assert_eq!(summary.diverged_step, Some(11));
    assert!(summary.energy_final.is_finite() && summary.energy_max.is_finite());
}

#[test]
fn energy_drift_of_velocity_verlet_is_second_order() {
    // Max energy error over a run scales like (w dt)^2 for a second-order symplectic method.
    let mut errs = Vec::new();
    for dt in [0.2, 0.1] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name("velocity-verlet").unwrap().init(&system).unwrap();
        let opts = RunOptions {
            dt,
            t_end: 200.0,
            energy_scale: Some(0.5),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let mut worst = 0.0f64;
        simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, s| {
            worst = worst.max((system.total_energy(s) - 0.5).abs());
        })
        .unwrap();
        errs.push(worst);
    }
    let ratio = errs[0] / errs[1];
    assert!((ratio - 4.0).abs() < 0.2, "ratio {ratio}");
}

#[test]
fn bad_steps_are_errors_and_leave_the_state_alone() {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    for name in timestep_integrators::method_names() {
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let before = state.clone();
            assert!(
                stepper.step(&system, &mut state, dt).is_err(),
                "{name} dt {dt}"
            );
            assert_eq!(before, state);
        }
        let mut short = timestep_model::State::at_rest(vec![0.0; 3]).unwrap();
        assert!(stepper.step(&system, &mut short, 0.1).is_err());
    }
    assert!(by_name("leapfrog-ish").is_err());
}
