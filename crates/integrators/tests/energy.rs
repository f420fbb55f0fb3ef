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

/// Largest |E - E0| over 1e5 steps of `name` on the unit oscillator at `dt`.
fn worst_energy_error(name: &str, dt: f64) -> f64 {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let mut stepper = by_name(name).unwrap().init(&system).unwrap();
    let opts = RunOptions::new(dt, 1e5 * dt, Some(0.5));
    let mut worst = 0.0f64;
    let summary = simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, s| {
        worst = worst.max((system.total_energy(s) - 0.5).abs());
    })
    .unwrap();
    assert_eq!(summary.steps, 100_000);
    assert!(!summary.diverged(), "{name} flagged diverged");
    worst
}

#[test]
fn symplectic_methods_keep_energy_bounded_where_forward_euler_diverges() {
    let dt = 0.5; // w dt = 0.5
                  // Each bound comes from the quadratic energy the method conserves exactly on this
                  // oscillator, and each is approached (more than half reached: no slack hiding a bug).
                  // Symplectic Euler conserves H = E -+ (dt/2) w^2 x v and |w x v| <= E, so
                  // |E - E0| <= (w dt / 2) E0 / (1 - w dt / 2) = 1/6 J.
                  // Velocity Verlet conserves H = (v^2 + (1 - q) w^2 x^2) / 2 with q = (w dt)^2 / 4, so
                  // |E - E0| <= q E0 / (1 - q) = 1/30 J.
    let q = dt * dt / 4.0;
    for (name, bound) in [
        ("symplectic-euler", (0.5 * dt / 2.0) / (1.0 - dt / 2.0)),
        ("velocity-verlet", q * 0.5 / (1.0 - q)),
    ] {
        let worst = worst_energy_error(name, dt);
        assert!(
            worst <= bound * (1.0 + 1e-9),
            "{name}: energy error {worst} > {bound}"
        );
        assert!(worst > 0.5 * bound, "{name}: {worst} far below {bound}");
    }
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let mut stepper = by_name("forward-euler").unwrap().init(&system).unwrap();
    let opts = RunOptions::new(dt, 1e5 * dt, Some(0.5));
    let summary = simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, _| {}).unwrap();
    assert!(summary.diverged(), "forward Euler not flagged");
    // E grows by 1.25 per step: 10 * 0.5 J above 0.5 J is passed at step ceil(ln 11 / ln 1.25) = 11.
    assert_eq!(summary.diverged_step, Some(11));
    assert!(summary.energy_final.is_finite() && summary.energy_max.is_finite());
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(64))]

    /// Symplectic behaviour without velocity-dependent forces, for every stable step:
    /// `H = (v^2 + (1 - q) w^2 x^2) / 2`, `q = (w dt)^2 / 4`, is an exact invariant of the
    /// leapfrog map, so it holds to round-off over 2000 steps at any `w dt < 2`.
    #[test]
    fn velocity_verlet_conserves_its_shadow_energy_to_round_off_without_damping(
        w in 0.5f64..20.0,
        w_dt in 0.01f64..1.99,
    ) {
        let (system, mut state) = oscillator(w * w, 0.0, 1.0);
        let dt = w_dt / w;
        let q = w_dt * w_dt / 4.0;
        let shadow =
            |s: &timestep_model::State| 0.5 * (s.v[3].powi(2) + (1.0 - q) * w * w * s.x[3].powi(2));
        let h0 = shadow(&state);
        let mut stepper = by_name("velocity-verlet").unwrap().init(&system).unwrap();
        for n in 0..2000 {
            stepper.step(&system, &mut state, dt).unwrap();
            let h = shadow(&state);
            proptest::prop_assert!((h / h0 - 1.0).abs() < 1e-11, "step {}: H/H0 = {}", n, h / h0);
        }
    }
}

#[test]
fn velocity_verlet_evaluates_forces_once_per_step_without_damping_and_twice_with_it() {
    let steps = 50;
    for (drag, evals) in [(0.0, steps + 1), (0.1, 2 * steps)] {
        let (system, mut state) = oscillator(1.0, drag, 1.0);
        let mut stepper = by_name("velocity-verlet").unwrap().init(&system).unwrap();
        for _ in 0..steps {
            stepper.step(&system, &mut state, 0.1).unwrap();
        }
        assert_eq!(stepper.stats().force_evals, evals, "drag {drag}");
        // A state changed from outside is not served from the cache.
        state.x[3] += 1e-3;
        stepper.step(&system, &mut state, 0.1).unwrap();
        // Two evaluations either way: the opening one afresh, the closing one.
        assert_eq!(stepper.stats().force_evals, evals + 2, "drag {drag}");
    }
}

#[test]
fn energy_drift_of_velocity_verlet_is_second_order() {
    // Max energy error over a run scales like (w dt)^2 for a second-order symplectic method.
    let mut errs = Vec::new();
    for dt in [0.2, 0.1] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name("velocity-verlet").unwrap().init(&system).unwrap();
        let opts = RunOptions::new(dt, 200.0, Some(0.5));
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
                    Err(StepError::InvalidDt {
                        dt: got,
                        at_time: None,
                    }) => {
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
