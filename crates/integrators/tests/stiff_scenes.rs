//! Stiff scenes where explicit methods fail and implicit ones hold (issue 3), and the
//! implicit midpoint rule's failure on stiff nonlinear springs.
mod common;
use common::run_scene;
use timestep_integrators::{
    by_name, Integrator, LinearizedBackwardEuler, RunSummary, TangentMode, ENERGY_RISE_FACTOR,
};
use timestep_scenes::builtin;

fn run(scene: &str, method: &str, dt: f64) -> RunSummary {
    let (state, summary) = run_scene(
        &builtin(scene).unwrap(),
        by_name(method).unwrap().as_ref(),
        dt,
    );
    assert!(
        state.is_finite(),
        "{method} on {scene}: non-finite final state"
    );
    summary
}

#[test]
fn implicit_methods_hold_where_explicit_ones_diverge() {
    for (scene, dt) in [("pendulum", 0.05), ("cloth-16", 1.0 / 60.0)] {
        for method in ["backward-euler", "linearized-backward-euler", "bdf2"] {
            let s = run(scene, method, dt);
            assert!(
                !s.diverged(),
                "{method} diverged on {scene} at dt {dt}: {s:?}"
            );
            assert_eq!(
                s.steps, s.planned_steps,
                "{method} stopped early on {scene}"
            );
            // Passive scene from rest: the energy never rises above its start.
            assert!(
                s.energy_max <= s.energy_initial + 1e-9,
                "{method} on {scene} gained energy"
            );
        }
        for method in ["forward-euler", "symplectic-euler", "rk4"] {
            let s = run(scene, method, dt);
            assert!(
                s.diverged(),
                "{method} did not diverge on {scene} at dt {dt}"
            );
        }
    }
}

#[test]
fn implicit_midpoint_is_bounded_on_pendulum_and_fine_cloth_but_not_coarse_cloth() {
    let s = run("pendulum", "implicit-midpoint", 0.05);
    assert!(!s.diverged(), "pendulum: {s:?}");
    let s = run("cloth-16", "implicit-midpoint", 1.0 / 120.0);
    assert!(!s.diverged(), "cloth-16 at 1/120: {s:?}");
    // At 1/60 the flipped stiff modes feed an exponential instability (the energy of a cloth
    // that starts at rest doubles about every 0.1 s, from ~1e-3 J at 0.1 s): it crosses the
    // divergence line (10x the energy scale, ~138 J) between steps 30 (0.5 s) and 75
    // (1.25 s); measured: step 60 (docs/methods.md). Stepped by hand to stop there.
    let sc = builtin("cloth-16").unwrap();
    let mut stepper = by_name("implicit-midpoint")
        .unwrap()
        .init(&sc.system)
        .unwrap();
    let mut state = sc.initial.clone();
    let e0 = sc.system.total_energy(&state);
    let line = ENERGY_RISE_FACTOR * sc.energy_scale();
    let diverged = (1..=75).find(|_| {
        let ok = stepper.step(&sc.system, &mut state, 1.0 / 60.0).is_ok();
        let rise = sc.system.total_energy(&state) - e0;
        !ok || rise.is_nan() || rise > line
    });
    let k = diverged.expect("cloth-16 at 1/60 not diverged within 75 steps");
    assert!((30..=75).contains(&k), "diverged at step {k}");
}

#[test]
fn a_compressed_cloth_with_an_indefinite_tangent_still_steps() {
    // Squeeze cloth-8 to 60% in x: compressed springs make dF/dx indefinite, so the
    // LL^T of M - dt^2 K fails at a large dt; the solver must fall back, not break.
    let mut sc = builtin("cloth-8").unwrap();
    for i in 0..sc.system.particle_count() {
        if !sc.system.particles().is_pinned(i) {
            sc.initial.x[3 * i] *= 0.6;
        }
    }
    let symmetric = LinearizedBackwardEuler {
        tangent: TangentMode::Symmetric,
        ..Default::default()
    };
    let methods: Vec<(Box<dyn Integrator>, bool)> = vec![
        (by_name("backward-euler").unwrap(), false),
        (by_name("bdf2").unwrap(), false),
        (Box::new(symmetric), true),
        // The default linearized method uses the definite tangent: Cholesky never fails.
        (by_name("linearized-backward-euler").unwrap(), false),
    ];
    for (method, must_fall_back) in methods {
        let name = method.info().name;
        let mut stepper = method.init(&sc.system).unwrap();
        let mut state = sc.initial.clone();
        for _ in 0..20 {
            stepper.step(&sc.system, &mut state, 0.1).unwrap();
        }
        assert!(state.is_finite(), "{name}");
        if must_fall_back {
            assert!(
                stepper.stats().cholesky_fallbacks > 0,
                "{name}: no indefinite tangent met"
            );
        }
    }
    let mut stepper = by_name("linearized-backward-euler")
        .unwrap()
        .init(&sc.system)
        .unwrap();
    let mut state = sc.initial.clone();
    stepper.step(&sc.system, &mut state, 0.1).unwrap();
    assert_eq!(stepper.stats().cholesky_fallbacks, 0);
}

#[test]
fn the_definite_tangent_keeps_linearized_backward_euler_stable_on_large_cloths() {
    // With the merely symmetrized tangent a near-singular indefinite matrix amplifies
    // buckling modes: cloth-32 blows up at 1/60 s. The default definite tangent holds.
    let sc = builtin("cloth-32").unwrap();
    for (tangent, diverges) in [
        (TangentMode::Symmetric, true),
        (TangentMode::Definite, false),
    ] {
        let method = LinearizedBackwardEuler {
            tangent,
            ..Default::default()
        };
        let (_, s) = run_scene(&sc, &method, 1.0 / 60.0);
        assert_eq!(s.diverged(), diverges, "{tangent:?}: {s:?}");
    }
}

#[test]
fn linearized_backward_euler_is_stable_on_cloth_64_at_60_steps_per_second() {
    // The claim of docs/methods.md and docs/benchmarks.md: with its default (definite)
    // tangent, one linear solve per step keeps cloth-64 stable at dt = 1/60 s for the whole
    // second (60 steps; about 3 s of CPU in the dev profile).
    let sc = builtin("cloth-64").unwrap();
    let dt = 1.0 / 60.0;
    let (state, s) = run_scene(
        &sc,
        by_name("linearized-backward-euler").unwrap().as_ref(),
        dt,
    );
    assert!(state.is_finite());
    assert!(!s.diverged(), "{s:?}");
    assert_eq!(s.steps, 60);
    // Not exactly dissipative on nonlinear springs: the energy rises 0.026 J at most
    // (0.2% of the energy scale, measured), far below the divergence line at 10x.
    assert!(
        s.energy_max <= s.energy_initial + 0.01 * sc.energy_scale(),
        "gained energy: {s:?}"
    );
    // The cloth did move: it fell under gravity.
    let moved = state
        .x
        .iter()
        .zip(&sc.initial.x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.1, "largest displacement {moved} m");
    // The merely symmetrized tangent on the same cloth blows up within the first steps
    // (docs/methods.md: at step 6): the test above is not vacuous at this dt.
    let symmetric = LinearizedBackwardEuler {
        tangent: TangentMode::Symmetric,
        ..Default::default()
    };
    let mut stepper = symmetric.init(&sc.system).unwrap();
    let mut state = sc.initial.clone();
    let line = sc.system.total_energy(&state) + ENERGY_RISE_FACTOR * sc.energy_scale();
    let blew_up = (1..=10).find(|_| {
        stepper.step(&sc.system, &mut state, dt).unwrap();
        let e = sc.system.total_energy(&state);
        e.is_nan() || e > line
    });
    assert!(
        blew_up.is_some(),
        "symmetric tangent held on cloth-64 for 10 steps"
    );
}
