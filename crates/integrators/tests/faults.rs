//! Numerical faults: a force that turns NaN mid-run, Newton failures recovered by half
//! steps, and long runs of the explicit methods.
mod common;
use common::*;
use timestep_integrators::{
    by_name, method_names, simulate, BackwardEuler, ImplicitOptions, RunOptions,
};
use timestep_model::{Force, JacobianSink, ModelError, Snapshot};
use timestep_scenes::builtin;

/// Adds NaN to every free particle once t > 0.5 s (a broken user force).
struct NanAfterHalfSecond;

impl Force for NanAfterHalfSecond {
    fn name(&self) -> &'static str {
        "nan-after-half-second"
    }
    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        Ok(())
    }
    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        if s.t > 0.5 {
            f.iter_mut().for_each(|a| *a += f64::NAN);
        }
    }
    fn add_jacobian(&self, _s: &Snapshot, _sink: &mut dyn JacobianSink) {}
}

#[test]
fn a_force_that_turns_nan_stops_the_run_at_that_step_with_a_finite_state() {
    for name in method_names() {
        let (mut system, mut state) = oscillator(1.0, 0.0, 1.0);
        system.add_force(NanAfterHalfSecond).unwrap();
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        let opts = RunOptions {
            dt: 0.1,
            t_end: 2.0,
            energy_scale: Some(0.5),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let mut observed_non_finite = false;
        let s = simulate(
            &system,
            stepper.as_mut(),
            &mut state,
            &opts,
            &mut |_, st| {
                observed_non_finite |= !st.is_finite();
            },
        )
        .unwrap();
        assert!(s.diverged(), "{name}: not reported");
        // Step 6 (t 0.5 -> 0.6) is the first whose evaluations pass t = 0.5 s: at its
        // inner stages or its end (implicit methods); forward Euler and symplectic Euler
        // evaluate only at the start of a step, so for them it is step 7.
        let k = s.diverged_step.unwrap();
        assert!((6..=7).contains(&k), "{name}: diverged at step {k}");
        assert!(
            (s.diverged_time.unwrap() - 0.1 * k as f64).abs() < 1e-12,
            "{name}"
        );
        assert!(
            state.is_finite() && !observed_non_finite,
            "{name}: NaN reached the output"
        );
        assert!(s.energy_final.is_finite() && s.energy_max.is_finite());
        assert!(s.non_finite || s.failure.is_some(), "{name}");
    }
}

#[test]
fn newton_failures_at_a_large_step_are_recovered_by_half_steps_and_reported() {
    // Two Newton iterations are too few for pendulum steps of 0.05 s: each failed step is
    // retried as two halves (recursively) and counted; the result is still a pendulum.
    let mut sc = builtin("pendulum").unwrap();
    sc.t_end = 1.0;
    let mut starved = ImplicitOptions::default();
    starved.newton.max_iters = 2;
    let mut results = Vec::new();
    for method in [BackwardEuler { options: starved }, BackwardEuler::default()] {
        let (state, s) = run_scene(&sc, &method, 0.05);
        assert!(!s.diverged(), "{s:?}");
        results.push((s, state));
    }
    assert!(results[0].0.rejected_steps > 0, "no retries reported");
    assert_eq!(results[1].0.rejected_steps, 0);
    for (s, state) in &results {
        // Backward Euler only dissipates, and the stiff spring (k = 1e4 N/m) keeps the bob
        // within a few mm of its rest length of 1 m.
        assert!(s.energy_max <= s.energy_initial + 1e-9);
        let r = (state.x[3].powi(2) + state.x[4].powi(2) + state.x[5].powi(2)).sqrt();
        assert!((r - 1.0).abs() < 0.01, "bob at radius {r}");
        assert!(state.x[4] < -0.1, "the bob did not swing down");
    }
}

#[test]
fn a_failure_that_survives_the_retries_is_an_error_and_the_state_is_kept() {
    let (mut system, mut state) = oscillator(1.0, 0.0, 1.0);
    system.add_force(NanAfterHalfSecond).unwrap();
    state.t = 0.6;
    let mut stepper = by_name("backward-euler").unwrap().init(&system).unwrap();
    let before = state.clone();
    let err = stepper.step(&system, &mut state, 0.1).unwrap_err();
    assert!(err.to_string().contains("failed after 6 retries"), "{err}");
    assert_eq!(state, before);
}

/// Velocity Verlet conserves `H = (v^2 + (1 - (w h)^2 / 4) w^2 x^2) / 2` exactly on the
/// oscillator, so `|E - E0| <= (w h)^2 / 4 * E0 / (1 - (w h)^2 / 4)`.
#[test]
fn velocity_verlet_energy_stays_within_its_shadow_bound_over_a_million_steps() {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let mut stepper = by_name("velocity-verlet").unwrap().init(&system).unwrap();
    let h = 0.1;
    let q = h * h / 4.0;
    let bound = q * 0.5 / (1.0 - q);
    let opts = RunOptions {
        dt: h,
        t_end: 1e6 * h,
        energy_scale: Some(0.5),
        max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
    };
    let mut worst = 0.0f64;
    let s = simulate(
        &system,
        stepper.as_mut(),
        &mut state,
        &opts,
        &mut |_, st| {
            worst = worst.max((system.total_energy(st) - 0.5).abs());
        },
    )
    .unwrap();
    assert_eq!(s.steps, 1_000_000);
    assert!(
        worst <= bound * (1.0 + 1e-6),
        "max |E - E0| = {worst} > {bound}"
    );
    assert!(
        worst > 0.5 * bound,
        "bound not approached: {worst} vs {bound}"
    );
}

/// A million steps of each explicit method at w dt = 0.1 (about 2 s in the dev profile, so it
/// runs with every `cargo test --workspace`).
#[test]
fn a_million_steps_of_every_explicit_method_end_bounded_or_reported() {
    // On the unit oscillator forward Euler's step matrix is sqrt(1 + h^2) times a rotation and
    // Heun's and midpoint's (1 - h^2/2) I + h A is sqrt(1 + h^4/4) times one, so the energy
    // grows by exactly g = 1 + h^2 or 1 + h^4/4 per step and first exceeds E0 + 10 E0 at step
    // ceil(ln 11 / ln g). Bounds for the bounded ones: RK4's |R(0.1 i)| < 1 only loses energy;
    // symplectic Euler's shadow energy gives E <= E0 / (1 - w h / 2).
    let h: f64 = 0.1;
    let first_step_above = |g: f64| (11f64.ln() / g.ln()).ceil() as usize;
    for (name, diverges_at, bound) in [
        (
            "forward-euler",
            Some(first_step_above(1.0 + h * h)),
            f64::NAN,
        ),
        (
            "heun",
            Some(first_step_above(1.0 + h.powi(4) / 4.0)),
            f64::NAN,
        ),
        (
            "midpoint",
            Some(first_step_above(1.0 + h.powi(4) / 4.0)),
            f64::NAN,
        ),
        ("rk4", None, 0.5),
        ("symplectic-euler", None, 0.5 / (1.0 - 0.05)),
    ] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        let opts = RunOptions {
            dt: h,
            t_end: 1e5,
            energy_scale: Some(0.5),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let s = simulate(&system, stepper.as_mut(), &mut state, &opts, &mut |_, _| {}).unwrap();
        assert_eq!(s.diverged_step, diverges_at, "{name}: {s:?}");
        // Forward Euler's energy overflows after about ln(1e308) / ln(1.01) = 71 000 steps: the
        // run stops there with the last finite state; every other run goes to t_end.
        if name != "forward-euler" {
            assert_eq!(s.steps, 1_000_000, "{name}");
        }
        assert!(state.is_finite() && s.energy_max.is_finite(), "{name}");
        if diverges_at.is_none() {
            assert!(
                s.energy_max <= bound * (1.0 + 1e-9),
                "{name}: {} > {bound}",
                s.energy_max
            );
        }
    }
}
