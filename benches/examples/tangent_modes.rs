//! Exact versus symmetrized tangent for the Newton-based implicit methods: Newton
//! iterations, factorizations and wall time per step on cloth scenes at dt = 1/60 s.
//!
//! `cargo run --release -p timestep-benches --example tangent_modes -- cloth-16 cloth-32`
use std::time::Instant;
use timestep_benches::scene;
use timestep_integrators::{
    BackwardEuler, Bdf2, ImplicitMidpoint, ImplicitOptions, Integrator, TangentMode,
};

fn main() {
    let names: Vec<String> = std::env::args().skip(1).collect();
    let names = if names.is_empty() {
        vec!["cloth-16".to_string()]
    } else {
        names
    };
    let dt = 1.0 / 60.0;
    println!(
        "{:<10} {:<18} {:<12} {:>7} {:>12} {:>10} {:>14}",
        "scene", "method", "tangent", "steps", "newton/step", "retries", "ms/step"
    );
    for name in &names {
        let sc = scene(name);
        for (tangent, energy_merit) in [
            (TangentMode::Exact, false),
            (TangentMode::Symmetric, false),
            (TangentMode::Definite, false),
            (TangentMode::Definite, true),
        ] {
            let options = ImplicitOptions {
                tangent,
                energy_merit,
                ..ImplicitOptions::default()
            };
            let methods: Vec<Box<dyn Integrator>> = vec![
                Box::new(BackwardEuler { options }),
                Box::new(Bdf2 { options }),
                Box::new(ImplicitMidpoint { options }),
            ];
            for method in methods {
                let mut stepper = method.init(&sc.system).expect("init");
                let mut state = sc.initial.clone();
                let steps = 30;
                let start = Instant::now();
                let mut ok = 0;
                for _ in 0..steps {
                    if stepper.step(&sc.system, &mut state, dt).is_err() {
                        break;
                    }
                    ok += 1;
                }
                let ms = start.elapsed().as_secs_f64() * 1e3 / ok.max(1) as f64;
                let stats = stepper.stats();
                println!(
                    "{:<10} {:<18} {:<12} {:>7} {:>12.2} {:>10} {:>14.2}",
                    name,
                    method.info().name,
                    format!("{tangent:?}{}", if energy_merit { "+E" } else { "" }),
                    ok,
                    stats.newton_iterations as f64 / ok.max(1) as f64,
                    stats.rejected_steps,
                    ms
                );
            }
        }
    }
}
