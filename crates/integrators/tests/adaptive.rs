//! Error-controlled steps of the embedded pairs: the embedded estimate's order, global error
//! against tolerance, dense output against a step ending at the frame time, the floor and
//! rejection limits, and the stiffness test.
mod common;
use common::{observed_order, oscillator, oscillator_error};
use timestep_integrators::{
    embedded_pair, simulate_adaptive, AdaptiveOptions, AdaptiveSummary, ExplicitRk, Observation,
    ParticleOde, StepError, Tolerances,
};
use timestep_model::{State, System};

const PAIRS: [&str; 3] = ["bs3", "dopri5", "tsit5"];

fn pair(name: &str) -> ExplicitRk {
    embedded_pair(name).expect("a pair")
}

fn y_of(state: &State) -> Vec<f64> {
    state.x.iter().chain(&state.v).copied().collect()
}

/// One trial step of `h` from the oscillator's initial state: `(y1, cache)`.
fn trial(
    rk: &ExplicitRk,
    system: &System,
    y0: &[f64],
    h: f64,
) -> (Vec<f64>, timestep_integrators::RkCache) {
    let mut cache = rk.cache(y0.len());
    let mut y1 = vec![0.0; y0.len()];
    rk.trial_step(
        &mut cache,
        &ParticleOde { system },
        0.0,
        y0,
        &mut y1,
        h,
        false,
    );
    (y1, cache)
}

#[test]
fn embedded_estimate_has_local_order_q_plus_one_on_oscillator() {
    let (system, state) = oscillator(1.0, 0.0, 1.0);
    let y0 = y_of(&state);
    for name in PAIRS {
        let rk = pair(name);
        let q = rk.tableau.embedded.as_ref().unwrap().order;
        let hs = [0.4, 0.2, 0.1, 0.05];
        // rtol = 0, atol = 1: the norm is the RMS of the estimate e = h sum (b - b^)_i k_i.
        let errs: Vec<f64> = hs
            .iter()
            .map(|&h| {
                let (y1, cache) = trial(&rk, &system, &y0, h);
                rk.error_norm(&cache, &y0, &y1, h, 0.0, 1.0)
            })
            .collect();
        let p = observed_order(&hs, &errs);
        eprintln!("{name}: estimate ~ h^{p:.3}");
        assert!(
            (p - f64::from(q + 1)).abs() < 0.15,
            "{name}: estimate ~ h^{p:.3}, expected h^{} ({errs:?})",
            q + 1
        );
    }
}

fn run(
    name: &str,
    system: &System,
    state: &mut State,
    options: &AdaptiveOptions,
) -> AdaptiveSummary {
    simulate_adaptive(system, &pair(name), state, options, &mut |_, _| {}).unwrap()
}

#[test]
fn global_error_falls_in_proportion_to_the_tolerance() {
    // With the step chosen so that the local error of order q + 1 meets tol, and local
    // extrapolation (the order-p solution is kept, p = q + 1), the global error scales as
    // tol^(p / (q + 1)) = tol^1 (HW I, II.4).
    for name in PAIRS {
        let tols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
        let errs: Vec<f64> = tols
            .iter()
            .map(|&tol| {
                let (system, mut state) = oscillator(1.0, 0.0, 1.0);
                let options =
                    AdaptiveOptions::new(Tolerances::new(tol, tol).unwrap(), 10.0, Some(0.5));
                let s = run(name, &system, &mut state, &options);
                assert!(
                    s.failure.is_none() && !s.diverged(),
                    "{name} at {tol}: {s:?}"
                );
                assert_eq!(state.t, 10.0);
                oscillator_error(&state)
            })
            .collect();
        let slope = observed_order(&tols, &errs);
        eprintln!("{name}: error ~ tol^{slope:.3} {errs:?}");
        assert!(
            (0.8..1.2).contains(&slope),
            "{name}: error ~ tol^{slope:.3} ({errs:?})"
        );
    }
}

#[test]
fn dense_output_matches_a_step_ending_at_the_frame_time_to_the_interpolation_order() {
    // Interpolant of order r: inside the step it errs by O(h^(r + 1)) from the solution, the
    // step of theta h ending at the frame by O(h^(p + 1)); their difference is O(h^(r + 1)).
    let (system, state) = oscillator(1.0, 0.1, 1.0);
    let y0 = y_of(&state);
    for name in PAIRS {
        let rk = pair(name);
        let r = rk
            .tableau
            .embedded
            .as_ref()
            .unwrap()
            .dense
            .as_ref()
            .unwrap()
            .order;
        let hs = [0.4, 0.2, 0.1, 0.05];
        for theta in [0.3, 0.5, 0.85] {
            let diffs: Vec<f64> = hs
                .iter()
                .map(|&h| {
                    let (_, cache) = trial(&rk, &system, &y0, h);
                    let mut dense = vec![0.0; y0.len()];
                    assert!(rk.dense_output(&cache, &y0, h, theta, &mut dense));
                    let (short, _) = trial(&rk, &system, &y0, theta * h);
                    dense
                        .iter()
                        .zip(&short)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                })
                .collect();
            let p = observed_order(&hs, &diffs);
            eprintln!("{name} theta {theta}: dense ~ h^{p:.3}");
            assert!(
                p > f64::from(r + 1) - 0.2,
                "{name} at theta {theta}: dense output ~ h^{p:.3}, expected h^{} ({diffs:?})",
                r + 1
            );
        }
        // At theta = 1 it is the step's end, to round-off.
        let (y1, cache) = trial(&rk, &system, &y0, 0.2);
        let mut dense = vec![0.0; y0.len()];
        rk.dense_output(&cache, &y0, 0.2, 1.0, &mut dense);
        for (a, b) in dense.iter().zip(&y1) {
            assert!((a - b).abs() < 1e-15, "{name}: theta = 1 off by {}", a - b);
        }
    }
}

#[test]
fn frames_come_at_exact_times_without_shortening_steps() {
    let (system, state) = oscillator(1.0, 0.0, 1.0);
    for name in ["dopri5", "tsit5"] {
        let tol = Tolerances::new(1e-8, 1e-8).unwrap();
        let mut plain_state = state.clone();
        let plain = run(
            name,
            &system,
            &mut plain_state,
            &AdaptiveOptions::new(tol, 10.0, None),
        );
        let options = AdaptiveOptions {
            frame_interval: Some(1.0 / 60.0),
            ..AdaptiveOptions::new(tol, 10.0, None)
        };
        let mut framed_state = state.clone();
        let mut frames = Vec::new();
        let framed = simulate_adaptive(
            &system,
            &pair(name),
            &mut framed_state,
            &options,
            &mut |o, s| {
                if let Observation::Frame(j) = o {
                    frames.push((j, s.t, oscillator_error(s)));
                }
            },
        )
        .unwrap();
        // The frames do not change the steps: same count, same bits at the end.
        assert_eq!(framed.accepted_steps, plain.accepted_steps, "{name}");
        assert_eq!(framed_state, plain_state, "{name}");
        assert!(
            framed.accepted_steps < 600 / 4,
            "{name}: {} steps",
            framed.accepted_steps
        );
        assert_eq!(frames.len(), 601, "{name}");
        for (j, t, err) in &frames {
            assert_eq!(*t, (*j as f64 * (1.0 / 60.0)).min(10.0), "{name} frame {j}");
            assert!(*err < 1e-6, "{name} frame {j} at t = {t}: error {err}");
        }
    }
}

#[test]
fn a_step_below_the_floor_is_a_typed_error_naming_time_and_step() {
    // rtol = atol = 1e-13 on the oscillator needs steps near 1e-3 s; a floor of 0.05 s
    // cannot hold them.
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let options = AdaptiveOptions {
        dt_floor: 0.05,
        initial_dt: Some(0.5),
        ..AdaptiveOptions::new(Tolerances::new(1e-13, 1e-13).unwrap(), 10.0, None)
    };
    let s = run("dopri5", &system, &mut state, &options);
    match s.failure {
        Some(StepError::StepSizeTooSmall { t, dt, floor }) => {
            assert_eq!(floor, 0.05);
            assert!(dt < floor && t < 10.0);
            let msg = s.failure.as_ref().unwrap().to_string();
            assert!(msg.contains(&format!("t = {t} s")), "{msg}");
            assert!(msg.contains("below the floor"), "{msg}");
        }
        other => panic!("expected StepSizeTooSmall, got {other:?}"),
    }
    // The state is the last accepted one, at its time.
    assert!(state.t < 10.0 && state.is_finite());
}

#[test]
fn rejections_in_a_row_are_bounded() {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let options = AdaptiveOptions {
        max_rejections: 2,
        dt_floor: 1e-300,
        initial_dt: Some(10.0),
        ..AdaptiveOptions::new(Tolerances::new(1e-13, 0.0).unwrap(), 10.0, None)
    };
    let s = run("tsit5", &system, &mut state, &options);
    assert_eq!(s.rejected_steps, 3, "{s:?}");
    assert!(matches!(
        s.failure,
        Some(StepError::TooManyRejections { rejections: 3, t, .. }) if t == 0.0
    ));
    let options = AdaptiveOptions {
        max_steps: 7,
        ..AdaptiveOptions::new(Tolerances::new(1e-6, 1e-6).unwrap(), 10.0, None)
    };
    let s = run("dopri5", &system, &mut state, &options);
    assert_eq!(s.accepted_steps + s.rejected_steps, 7);
    assert!(matches!(
        s.failure,
        Some(StepError::StepBudgetExhausted { attempts: 7, .. })
    ));
}

#[test]
fn bad_setups_are_refused_before_the_first_step() {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let options = AdaptiveOptions::new(Tolerances::new(1e-6, 1e-6).unwrap(), 1.0, None);
    let rk4 = ExplicitRk::rk4();
    let err = simulate_adaptive(&system, &rk4, &mut state, &options, &mut |_, _| {}).unwrap_err();
    assert!(err.to_string().contains("no error estimate"), "{err}");
    for bad in [0.0, -1.0, f64::NAN] {
        let options = AdaptiveOptions {
            initial_dt: Some(bad),
            ..options
        };
        assert!(simulate_adaptive(
            &system,
            &pair("dopri5"),
            &mut state,
            &options,
            &mut |_, _| {}
        )
        .is_err());
        let options = AdaptiveOptions {
            frame_interval: Some(bad),
            ..options
        };
        assert!(simulate_adaptive(
            &system,
            &pair("dopri5"),
            &mut state,
            &options,
            &mut |_, _| {}
        )
        .is_err());
    }
}

#[test]
fn fsal_pairs_evaluate_stages_minus_one_per_accepted_step() {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    for name in PAIRS {
        state.clone_from(&oscillator(1.0, 0.0, 1.0).1);
        let rk = pair(name);
        let s = run(
            name,
            &system,
            &mut state,
            &AdaptiveOptions::new(Tolerances::new(1e-7, 1e-7).unwrap(), 10.0, None),
        );
        let stages = rk.tableau.stages() as u64;
        let attempts = (s.accepted_steps + s.rejected_steps) as u64;
        // Two for the starting step, then s - 1 per attempt (the first stage is known).
        assert_eq!(s.force_evals, 2 + attempts * (stages - 1), "{name}: {s:?}");
    }
}

fn scene_run(scene: &str, name: &str, tol: f64) -> (AdaptiveSummary, timestep_scenes::Scene) {
    let sc = timestep_scenes::builtin(scene).unwrap();
    let mut state = sc.initial.clone();
    let options = AdaptiveOptions::new(
        Tolerances::new(tol, tol).unwrap(),
        sc.t_end,
        Some(sc.energy_scale()),
    );
    let s = run(name, &sc.system, &mut state, &options);
    (s, sc)
}

/// Largest |lambda| of the linearised first-order system at the scene's initial state, by
/// power iteration with finite-difference Jacobian products (two iterations per estimate, so
/// a complex pair does not make it oscillate).
fn spectral_radius(sc: &timestep_scenes::Scene) -> f64 {
    use timestep_integrators::OdeSystem;
    let ode = ParticleOde { system: &sc.system };
    let y0 = y_of(&sc.initial);
    let n = y0.len();
    let mut f0 = vec![0.0; n];
    ode.rhs(0.0, &y0, &mut f0);
    let jv = |v: &[f64], out: &mut [f64]| {
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let eps = 1e-7 / norm;
        let yp: Vec<f64> = y0.iter().zip(v).map(|(y, d)| y + eps * d).collect();
        ode.rhs(0.0, &yp, out);
        for (o, f) in out.iter_mut().zip(&f0) {
            *o = (*o - f) / eps;
        }
    };
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut v: Vec<f64> = (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
        .collect();
    let (mut w, mut u) = (vec![0.0; n], vec![0.0; n]);
    let mut rho = 0.0;
    for _ in 0..400 {
        jv(&v, &mut w);
        jv(&w, &mut u);
        rho = (norm(&u) / norm(&v)).sqrt();
        let s = norm(&u);
        for (vi, ui) in v.iter_mut().zip(&u) {
            *vi = ui / s;
        }
    }
    rho
}

#[test]
fn stiffness_is_reported_once_on_cloth_with_its_fastest_mode_and_bounded_rejections() {
    // cloth-16's fastest mode (w = 3562 rad/s, zeta = 0.178, docs/stability.md) holds an
    // explicit step near 3.3 / w whatever the tolerance: Hairer's test must fire.
    let (s, sc) = scene_run("cloth-16", "dopri5", 1e-3);
    let rho = spectral_radius(&sc);
    assert!((3000.0..4200.0).contains(&rho), "power iteration: {rho}");
    let found = s.stiffness.expect("stiffness detected");
    assert!(
        s.stiffness_detected && s.failure.is_none() && !s.diverged(),
        "{s:?}"
    );
    assert!(
        (0.8..1.5).contains(&(found.frequency / rho)),
        "estimated {} rad/s against |lambda|max {rho}",
        found.frequency
    );
    // The step is held near the stability limit by rejections, not an endless loop.
    assert!(s.rejected_steps * 10 < s.accepted_steps, "{s:?}");
    assert!(s.dt_min > 2.0 / rho && s.dt_min < 3.5 / rho, "{s:?}");
    // Negative control: the oscillator at a tight tolerance is held by accuracy.
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    for name in ["dopri5", "tsit5"] {
        let s = run(
            name,
            &system,
            &mut state.clone(),
            &AdaptiveOptions::new(Tolerances::new(1e-8, 1e-8).unwrap(), 10.0, None),
        );
        assert!(!s.stiffness_detected, "{name}: {s:?}");
    }
    state.t = 0.0;
}

#[test]
fn tsit5_detects_stiffness_on_cloth_too() {
    let (s, sc) = scene_run("cloth-16", "tsit5", 1e-3);
    let rho = spectral_radius(&sc);
    let found = s.stiffness.expect("stiffness detected");
    assert!(
        (0.8..2.5).contains(&(found.frequency / rho)),
        "estimated {} rad/s against |lambda|max {rho}",
        found.frequency
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// For any tolerances and first step, a run ends: at t_end, or stopped with a typed
    /// failure at the last accepted state, within its attempt budget; the accepted error
    /// control keeps the oscillator's error within a modest multiple of the tolerance.
    #[test]
    fn every_tolerance_ends_at_t_end_or_with_a_typed_stop(
        log_rtol in -12.0f64..-1.0,
        atol in proptest::prop_oneof![proptest::strategy::Just(0.0), 1e-12f64..1e-3],
        log_dt in -9.0f64..1.0,
        which in 0usize..3,
    ) {
        let name = PAIRS[which];
        let rtol = 10f64.powf(log_rtol);
        let (system, mut state) = oscillator(1.0, 0.1, 1.0);
        let options = AdaptiveOptions {
            initial_dt: Some(10f64.powf(log_dt)),
            max_steps: 200_000,
            ..AdaptiveOptions::new(Tolerances::new(rtol, atol).unwrap(), 10.0, Some(0.5))
        };
        let s = run(name, &system, &mut state, &options);
        proptest::prop_assert!(s.accepted_steps + s.rejected_steps <= 200_000);
        proptest::prop_assert!(state.is_finite());
        match &s.failure {
            None => {
                proptest::prop_assert_eq!(state.t, 10.0);
                proptest::prop_assert!(!s.diverged());
                // The damped oscillator's known answer (scenes.md): x(10) within 300x the looser
                // tolerance (bs3 at atol 6e-4 ends 0.018 m off, 30x).
                let w = (1.0f64 - 1.0 / 400.0).sqrt();
                let exact = (-0.5f64).exp() * ((w * 10.0).cos() + (w * 10.0).sin() / (20.0 * w));
                let err = (state.x[3] - exact).abs();
                proptest::prop_assert!(err < 300.0 * rtol.max(atol) + 1e-9, "{} rtol {}: err {}", name, rtol, err);
            }
            Some(StepError::StepSizeTooSmall { .. } | StepError::StepBudgetExhausted { .. }) => {}
            Some(other) => proptest::prop_assert!(false, "{name}: unexpected {other}"),
        }
    }
}
