//! Modified Newton and lagged factorizations allocate nothing per step, refreshes included:
//! after set-up and a warm-up, backward Euler, implicit midpoint and BDF2 on `cloth-16` with each
//! linear-solver choice step through moving cloth at 1/60 s (poor contraction and rejected
//! reuses refresh the factorization), a change of step size (a lagged factor is refreshed on
//! the coefficient rule) and a `reset` (a forced refresh), counted by a global allocator.
//! The counter (`common/counting_alloc.rs`) sees this thread only: the methods run at the
//! default one thread, where the solver starts no other thread.
use timestep_integrators::{
    BackwardEuler, Bdf2, ImplicitMidpoint, ImplicitOptions, Integrator, LinearSolverChoice,
};
use timestep_scenes::builtin;

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[test]
fn steps_with_reuse_and_refreshes_allocate_nothing() {
    let scene = builtin("cloth-16").unwrap();
    let system = &scene.system;
    for linear_solver in [
        LinearSolverChoice::Direct,
        LinearSolverChoice::Mixed,
        LinearSolverChoice::Lagged,
    ] {
        let options = ImplicitOptions {
            linear_solver,
            ..ImplicitOptions::default()
        };
        let methods: [Box<dyn Integrator>; 3] = [
            Box::new(BackwardEuler { options }),
            Box::new(ImplicitMidpoint { options }),
            Box::new(Bdf2 { options }),
        ];
        for method in methods {
            let name = method.info().name;
            let mut stepper = method.init(system).unwrap();
            let mut state = scene.initial.clone();
            // Warm-up: the first step sizes faer's LU and LDL^T buffers if they are needed.
            for dt in [1.0 / 60.0, 1.0 / 120.0] {
                stepper.step(system, &mut state, dt).unwrap();
            }
            let stats = stepper.stats();
            let before = allocations();
            for k in 0..8 {
                // Alternate step sizes (coefficient refreshes), and reset once (a forced one).
                let dt = if k % 4 == 3 { 1.0 / 120.0 } else { 1.0 / 60.0 };
                if k == 6 {
                    stepper.reset();
                }
                stepper.step(system, &mut state, dt).unwrap();
            }
            let count = allocations() - before;
            let after = stepper.stats();
            assert_eq!(count, 0, "{name} {linear_solver:?}: {count} allocations");
            assert!(state.is_finite());
            assert!(
                after.refactorizations > stats.refactorizations,
                "{name} {linear_solver:?}: no refresh in the counted steps"
            );
        }
    }
}
