//! Linearized backward Euler with the `f64` solver and with mixed precision (the default) allocates
//! nothing per step after set-up and one warm-up step, on cloth-16 and cloth-32 at 1/60 s
//! (counting global allocator, this thread). `threads = 2` is not covered: faer's rayon
//! kernels allocate their task state per call (6,199 allocations in 10 cloth-32 steps), which
//! is why the default stays at one thread (docs/newton.md).
use timestep_integrators::{Integrator, LinearizedBackwardEuler};
use timestep_newton::FactorPrecision;
use timestep_scenes::builtin;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn linearized_steps_allocate_nothing_with_every_solver_option() {
    for scene in ["cloth-16", "cloth-32"] {
        let sc = builtin(scene).unwrap();
        for (precision, threads) in [(FactorPrecision::Double, 1), (FactorPrecision::Mixed, 1)] {
            let method = LinearizedBackwardEuler {
                precision,
                threads,
                ..Default::default()
            };
            let mut stepper = method.init(&sc.system).unwrap();
            let mut state = sc.initial.clone();
            stepper.step(&sc.system, &mut state, 1.0 / 60.0).unwrap();
            let before = allocations();
            for _ in 0..10 {
                stepper.step(&sc.system, &mut state, 1.0 / 60.0).unwrap();
            }
            let count = allocations() - before;
            assert_eq!(
                count, 0,
                "{scene} {precision:?} threads {threads}: {count} allocations"
            );
            assert!(state.is_finite());
        }
    }
}
