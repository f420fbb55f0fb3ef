//! Stiff scenes where explicit methods fail and implicit ones hold (issue 3), and the
//! implicit midpoint rule's failure on stiff nonlinear springs.
mod common;
use common::run_scene;
use timestep_integrators::{by_name, Integrator, LinearizedBackwardEuler, RunSummary, TangentMode};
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
    // At 1/60 a cloth that starts at rest gains hundreds to thousands of joules: reported.
    let s = run("cloth-16", "implicit-midpoint", 1.0 / 60.0);
    assert!(s.diverged(), "cloth-16 at 1/60 not reported: {s:?}");
    assert!(s.energy_max > 100.0, "energy max {}", s.energy_max);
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
