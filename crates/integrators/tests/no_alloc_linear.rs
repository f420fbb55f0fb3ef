//! Linearized backward Euler with the `f64` solver and with mixed precision (the default), fresh
//! or lagged, allocates nothing per step after set-up and one warm-up step, on cloth-16 and
//! cloth-32 at 1/60 s falling (lagged: CG failures, back-off, refactorizations) and on cloth-16
//! at rest (lagged: converged CG) (counting global allocator, this thread). `threads = 2` is not covered: faer's rayon
//! kernels allocate their task state per call (6,199 allocations in 10 cloth-32 steps), which
//! is why the default stays at one thread (docs/newton.md).
use timestep_integrators::{Integrator, LinearizedBackwardEuler};
use timestep_newton::FactorPrecision;
use timestep_scenes::builtin;

mod common;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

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
            let before = allocations();
            for _ in 0..10 {
                stepper.step(&sc.system, &mut state, 1.0 / 60.0).unwrap();
            }
            let count = allocations() - before;
            assert_eq!(
                count, 0,
                "{scene} (at rest: {rest}) {precision:?} threads {threads} lagged {lagged}: \
                 {count} allocations"
            );
            assert!(state.is_finite());
        }
    }
}
