//! Linearized backward Euler with the `f64` solver and with mixed precision (forced here; the
//! method's default is `Auto`, which picks by the factor's flop count), fresh or lagged,
//! allocates nothing per step after set-up and one warm-up step, on cloth-16 and cloth-32 at
//! 1/60 s falling (lagged: CG failures, back-off, refactorizations) and on cloth-16 at rest
//! (lagged: converged CG). Each case asserts from the stepper's counters, over the counted
//! steps, that the paths it names were taken: a factorization every step when fresh, an `f32`
//! factor whenever the precision is mixed, a CG failure and its refactorization when lagged
//! and falling, a step solved by converged CG (no factorization) when lagged at rest.
//!
//! The counter (`common/counting_alloc.rs`) sees this thread only: every case runs at
//! `threads = 1`, where the solver starts no other thread. `threads = 2` is not covered:
//! faer's rayon kernels allocate their task state per call (6,199 allocations in 10 cloth-32
//! steps), which is why the default stays at one thread (docs/newton.md).
use timestep_integrators::{EvalStats, Integrator, LinearizedBackwardEuler};
use timestep_newton::FactorPrecision;
use timestep_scenes::builtin;

mod common;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

/// Steps in the counted window.
const STEPS: u64 = 10;

/// The paths a case names, checked on the counters' change over the counted steps.
fn assert_paths_taken(
    case: &str,
    precision: FactorPrecision,
    lagged: bool,
    rest: bool,
    d: &EvalStats,
) {
    let attempts = STEPS + 2 * d.rejected_steps;
    if !lagged {
        assert!(
            d.factorizations >= attempts,
            "{case}: a factorization every step: {d:?}"
        );
    }
    if precision == FactorPrecision::Mixed {
        // Every factorization is an f32 one or a counted f64 fallback: none silently in f64.
        assert_eq!(
            d.factorizations,
            d.mixed_factorizations + d.f64_fallbacks,
            "{case}: {d:?}"
        );
    }
    if precision == FactorPrecision::Double {
        assert_eq!(d.mixed_factorizations, 0, "{case}: an f32 factor: {d:?}");
    }
    if lagged && !rest {
        assert!(d.refactorizations > 0, "{case}: no CG failure: {d:?}");
        assert!(d.factorizations > 0, "{case}: no refactorization: {d:?}");
    }
    if lagged && rest {
        assert!(
            d.factorizations < attempts,
            "{case}: no step solved by CG alone: {d:?}"
        );
        assert!(d.linear_iterations > 0, "{case}: no CG iteration: {d:?}");
    }
}

fn difference(after: EvalStats, before: EvalStats) -> EvalStats {
    EvalStats {
        force_evals: after.force_evals - before.force_evals,
        jacobian_evals: after.jacobian_evals - before.jacobian_evals,
        factorizations: after.factorizations - before.factorizations,
        newton_iterations: after.newton_iterations - before.newton_iterations,
        rejected_steps: after.rejected_steps - before.rejected_steps,
        cholesky_fallbacks: after.cholesky_fallbacks - before.cholesky_fallbacks,
        linear_iterations: after.linear_iterations - before.linear_iterations,
        refactorizations: after.refactorizations - before.refactorizations,
        f64_fallbacks: after.f64_fallbacks - before.f64_fallbacks,
        mixed_factorizations: after.mixed_factorizations - before.mixed_factorizations,
    }
}

#[test]
fn linearized_steps_allocate_nothing_with_every_solver_option() {
    let at_rest = |sc: &timestep_scenes::Scene| common::settled(&sc.system, &sc.initial, 400, 0.1);
    for (scene, rest) in [("cloth-16", false), ("cloth-32", false), ("cloth-16", true)] {
        let sc = builtin(scene).unwrap();
        let start = if rest {
            at_rest(&sc)
        } else {
            sc.initial.clone()
        };
        for (precision, threads, lagged) in [
            (FactorPrecision::Double, 1, false),
            (FactorPrecision::Mixed, 1, false),
            (FactorPrecision::Double, 1, true),
            (FactorPrecision::Mixed, 1, true),
        ] {
            let method = LinearizedBackwardEuler {
                precision,
                threads,
                lagged,
                ..Default::default()
            };
            let mut stepper = method.init(&sc.system).unwrap();
            let mut state = start.clone();
            stepper.step(&sc.system, &mut state, 1.0 / 60.0).unwrap();
            let stats_before = stepper.stats();
            let before = allocations();
            for _ in 0..STEPS {
                stepper.step(&sc.system, &mut state, 1.0 / 60.0).unwrap();
            }
            let count = allocations() - before;
            let case = format!(
                "{scene} (at rest: {rest}) {precision:?} threads {threads} lagged {lagged}"
            );
            assert_eq!(count, 0, "{case}: {count} allocations");
            assert!(state.is_finite());
            let d = difference(stepper.stats(), stats_before);
            assert_paths_taken(&case, precision, lagged, rest, &d);
            if precision == FactorPrecision::Mixed {
                // The factor CG preconditions with (or every step's) is f32.
                assert!(
                    stepper.stats().mixed_factorizations > 0,
                    "{case}: never an f32 factor"
                );
            }
        }
    }
}
