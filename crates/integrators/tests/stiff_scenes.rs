//! Stiff scenes where explicit methods fail and implicit ones hold (issue 3), and the
//! implicit midpoint rule's failure on stiff nonlinear springs.
use timestep_integrators::{by_name, simulate, RunOptions, RunSummary};
use timestep_scenes::builtin;

fn run(scene: &str, method: &str, dt: f64) -> RunSummary {
    let sc = builtin(scene).unwrap();
    let mut stepper = by_name(method).unwrap().init(&sc.system).unwrap();
    let mut state = sc.initial.clone();
    let opts = RunOptions {
        dt,
        t_end: sc.t_end,
        energy_scale: Some(sc.energy_scale()),
    };
    let s = simulate(
        &sc.system,
        stepper.as_mut(),
        &mut state,
        &opts,
        &mut |_, _| {},
    )
    .unwrap();
    assert!(
        state.is_finite(),
        "{method} on {scene}: non-finite final state"
    );
    s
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
    // LL^T of M - dt^2 K can fail at a large dt; the solver must fall back, not break.
    let mut sc = builtin("cloth-8").unwrap();
    for i in 0..sc.system.particle_count() {
        if !sc.system.particles().is_pinned(i) {
            sc.initial.x[3 * i] *= 0.6;
        }
    }
    for method in ["backward-euler", "linearized-backward-euler", "bdf2"] {
        let mut stepper = by_name(method).unwrap().init(&sc.system).unwrap();
        let mut state = sc.initial.clone();
        for _ in 0..20 {
            stepper.step(&sc.system, &mut state, 0.1).unwrap();
        }
        assert!(state.is_finite(), "{method}");
        if method == "linearized-backward-euler" {
            // Its symmetrized tangent goes to Cholesky first: the fallback must have fired.
            assert!(
                stepper.stats().cholesky_fallbacks > 0,
                "no indefinite tangent met"
            );
        }
    }
}
