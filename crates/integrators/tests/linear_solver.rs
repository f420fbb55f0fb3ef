//! The linear-solver side of the implicit steps: lower-triangle assembly equals the lower
//! triangle of the full assembly; linearized backward Euler with mixed precision follows the
//! `f64` trajectory and stays stable on cloth-64 at 1/60 s; two threads give the same bits.

use timestep_integrators::{Integrator, LinearizedBackwardEuler, TangentAssembler, TangentMode};
use timestep_model::State;
use timestep_newton::FactorPrecision;
use timestep_scenes::builtin;

const DT: f64 = 1.0 / 60.0;

/// `steps` steps of `method` on `scene` from its initial state.
fn run(scene: &str, method: &LinearizedBackwardEuler, steps: usize) -> (State, u64) {
    let sc = builtin(scene).unwrap();
    let mut stepper = method.init(&sc.system).unwrap();
    let mut state = sc.initial.clone();
    for _ in 0..steps {
        stepper.step(&sc.system, &mut state, DT).unwrap();
    }
    (state, stepper.stats().rejected_steps)
}

#[test]
fn lower_assembly_is_the_lower_triangle_of_the_full_one() {
    let sc = builtin("cloth-16").unwrap();
    // A deformed, moving state: a few steps into the fall.
    let (state, _) = run("cloth-16", &LinearizedBackwardEuler::default(), 10);
    let symmetric_exact = sc.system.jacobian_is_symmetric();
    for mode in [
        TangentMode::Definite,
        TangentMode::Symmetric,
        TangentMode::Exact,
    ] {
        if mode == TangentMode::Exact && !symmetric_exact {
            continue;
        }
        let asm = TangentAssembler::new(&sc.system, mode).unwrap();
        let p = asm.pattern();
        let mut full = vec![0.0; p.nnz()];
        let mut lower = vec![7.0; p.nnz()]; // the upper slots must stay untouched
        let (mut kv_full, mut kv_lower) = (vec![0.0; sc.system.dof()], vec![0.0; sc.system.dof()]);
        let (x, v, t) = (&state.x, &state.v, state.t);
        asm.assemble(
            &sc.system,
            x,
            v,
            t,
            DT,
            DT * DT,
            &mut full,
            Some((v, &mut kv_full)),
        );
        asm.assemble_lower(
            &sc.system,
            x,
            v,
            t,
            DT,
            DT * DT,
            &mut lower,
            Some((v, &mut kv_lower)),
        );
        assert_eq!(kv_full, kv_lower, "{mode:?}: K v");
        let mut upper_entries = 0;
        for j in 0..p.dim() {
            for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                let i = p.row_idx()[s];
                if i >= j {
                    let tol = 1e-14 * full[s].abs().max(1.0);
                    assert!((lower[s] - full[s]).abs() <= tol, "{mode:?} ({i}, {j})");
                } else {
                    assert_eq!(lower[s], 7.0, "{mode:?}: upper slot ({i}, {j}) written");
                    upper_entries += 1;
                }
            }
        }
        assert!(upper_entries > 0);
    }
}

#[test]
fn mixed_precision_follows_the_f64_trajectory() {
    for scene in ["cloth-16", "cloth-32"] {
        let double = LinearizedBackwardEuler {
            precision: FactorPrecision::Double,
            ..Default::default()
        };
        let mixed = LinearizedBackwardEuler {
            precision: FactorPrecision::Mixed,
            ..Default::default()
        };
        let (a, _) = run(scene, &double, 30);
        let (b, _) = run(scene, &mixed, 30);
        let diff =
            a.x.iter()
                .zip(&b.x)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            diff < 1e-9,
            "{scene}: positions differ by {diff:e} m after 30 steps"
        );
        assert!(a.x != b.x, "{scene}: the f32 factor was not used");
    }
}

#[test]
fn mixed_precision_stays_stable_on_cloth_64() {
    // 20 steps from rest at 1/60 s: no halved step, and the f64 trajectory to 1e-8 m (kept
    // short for the dev profile; the 60-step runs are the benchmarks).
    let mixed = LinearizedBackwardEuler {
        precision: FactorPrecision::Mixed,
        ..Default::default()
    };
    let double = LinearizedBackwardEuler {
        precision: FactorPrecision::Double,
        ..Default::default()
    };
    let (a, rejected_a) = run("cloth-64", &double, 20);
    let (b, rejected_b) = run("cloth-64", &mixed, 20);
    assert_eq!((rejected_a, rejected_b), (0, 0));
    let diff =
        a.x.iter()
            .zip(&b.x)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(diff < 1e-8, "positions differ by {diff:e} m");
}

/// Only with threads compiled in (the `parallel` feature, which the benches crate turns on for
/// `cargo test --workspace`); without it both runs would be sequential and the test vacuous.
#[cfg(feature = "parallel")]
#[test]
fn two_threads_give_the_same_bits_on_cloth_64() {
    for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
        let method = |threads| LinearizedBackwardEuler {
            precision,
            threads,
            ..Default::default()
        };
        let (a, _) = run("cloth-64", &method(1), 5);
        let (b, _) = run("cloth-64", &method(2), 5);
        assert!(
            a.x == b.x && a.v == b.v,
            "{precision:?}: 1 and 2 threads differ"
        );
    }
}
