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
    use timestep_integrators::{IntegratorError, StepError};
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    for name in timestep_integrators::method_names() {
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        // Once from the initial state and once after a good step (BDF2 then has history).
        for warm in [false, true] {
            if warm {
                stepper.step(&system, &mut state, 0.1).unwrap();
            }
            for dt in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let before = state.clone();
                match stepper.step(&system, &mut state, dt) {
                    Err(StepError::InvalidDt { dt: got }) => {
                        assert_eq!(got.to_bits(), dt.to_bits(), "{name}: dt reported");
                    }
                    other => panic!("{name} dt {dt}: {other:?}"),
                }
                assert_eq!(before, state, "{name} dt {dt}: state changed");
            }
        }
        for (what, mut bad) in [
            (
                "positions",
                timestep_model::State::at_rest(vec![0.0; 3]).unwrap(),
            ),
            (
                "velocities",
                timestep_model::State {
                    x: vec![0.0; 6],
                    v: vec![0.0; 9],
                    t: 0.0,
                },
            ),
        ] {
            let before = bad.clone();
            match stepper.step(&system, &mut bad, 0.1) {
                Err(StepError::DimensionMismatch {
                    what: got,
                    expected: 6,
                    found,
                }) => {
                    assert_eq!(got, what, "{name}");
                    assert_eq!(found, if what == "positions" { 3 } else { 9 }, "{name}");
                }
                other => panic!("{name} with bad {what}: {other:?}"),
            }
            assert_eq!(before, bad, "{name}: rejected state changed");
        }
    }
    assert!(matches!(
        by_name("leapfrog-ish"),
        Err(IntegratorError::UnknownMethod { name, .. }) if name == "leapfrog-ish"
    ));
}
