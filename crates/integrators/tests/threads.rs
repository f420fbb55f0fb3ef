//! The explicit methods give the same bits at 1 and 2 threads on cloth-64 (23,938 springs,
//! above the kernels' parallel threshold), where the spring force splits across the pool.
//! Meaningful with the `parallel` feature (on in `cargo test --workspace`: the CLI and the
//! benches enable it); without it both pools run the one-thread path.
use timestep_integrators::by_name;
use timestep_scenes::builtin;

/// The state after `steps` steps of `method` at `dt` on cloth-64 in a pool of `threads`.
fn run(method: &str, threads: usize, steps: usize) -> (Vec<u64>, Vec<u64>) {
    let scene = builtin("cloth-64").unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut stepper = by_name(method).unwrap().init(&scene.system).unwrap();
        let mut state = scene.initial.clone();
        for _ in 0..steps {
            stepper.step(&scene.system, &mut state, 5e-5).unwrap();
        }
        let bits = |a: &[f64]| a.iter().map(|x| x.to_bits()).collect();
        (bits(&state.x), bits(&state.v))
    })
}

#[test]
fn explicit_methods_have_the_same_bits_at_one_and_two_threads() {
    for method in ["symplectic-euler", "velocity-verlet", "rk4"] {
        let one = run(method, 1, 15);
        let two = run(method, 2, 15);
        assert!(one == two, "{method}: 1 and 2 threads differ");
    }
}
