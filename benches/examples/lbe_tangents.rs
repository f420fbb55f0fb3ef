//! Linearized backward Euler with each tangent mode on cloth, chain and pendulum scenes:
//! which runs diverge, and the cost per step.
//!
//! `cargo run --release -p timestep-benches --example lbe_tangents` (the scenes of
//! docs/benchmarks.md), or `-- SCENE...` for given scenes at dt = 1/60 s (CI: `cloth-8`).
use timestep_benches::scene;
use timestep_integrators::{
    simulate, Integrator, LinearizedBackwardEuler, RunOptions, TangentMode,
};
fn main() {
    let given: Vec<(String, f64)> = std::env::args()
        .skip(1)
        .map(|name| (name, 1.0 / 60.0))
        .collect();
    let documented = [
        ("cloth-16", 1.0 / 60.0),
        ("cloth-16", 0.1),
        ("cloth-32", 1.0 / 60.0),
        ("cloth-64", 1.0 / 60.0),
        ("pendulum", 0.5),
        ("pendulum", 0.05),
        ("chain-16", 0.1),
    ]
    .map(|(name, dt)| (name.to_string(), dt));
    let runs = if given.is_empty() {
        documented.to_vec()
    } else {
        given
    };
    for (name, dt) in runs {
        let name = name.as_str();
        let sc = scene(name);
        for tangent in [
            TangentMode::Symmetric,
            TangentMode::Definite,
            TangentMode::Exact,
        ] {
            let m = LinearizedBackwardEuler {
                tangent,
                ..Default::default()
            };
            let mut st = m.init(&sc.system).unwrap();
            let mut s = sc.initial.clone();
            let o = RunOptions {
                dt,
                t_end: sc.t_end,
                energy_scale: Some(sc.energy_scale()),
                max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
            };
            let t0 = std::time::Instant::now();
            let r = simulate(&sc.system, st.as_mut(), &mut s, &o, &mut |_, _| {}).unwrap();
            println!("{name:<9} dt {dt:.4} {tangent:<9?}: diverged at {:?}, energy max {:.3e} J, final {:.3e} J, Cholesky fallbacks {}, {:.1} ms/step", r.diverged_step, r.energy_max, r.energy_final, st.stats().cholesky_fallbacks, t0.elapsed().as_secs_f64() * 1e3 / r.steps.max(1) as f64);
        }
    }
}
