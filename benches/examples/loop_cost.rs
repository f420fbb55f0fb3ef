//! Run `STEPS` symplectic Euler steps on a scene (default cloth-64, dt = 7e-5 s) one of three
//! ways, for load-independent counts (`valgrind --tool=callgrind`, `perf stat -e task-clock`)
//! of the loops `benches/benches/baseline.rs` times:
//!
//! `cargo run --release -p timestep-benches --example loop_cost -- {plain|step|simulate} STEPS [SCENE]`
//!
//! - `plain`: the hand-written loop (`plain_loop.rs`);
//! - `step`: `Stepper::step` in a loop;
//! - `simulate`: one `simulate` run of `STEPS` steps (divergence monitoring included).
//!
//! Set-up (scene, stepper, two warm-up steps) is the same for all three: subtract a run of
//! 0 steps to get the cost of the steps alone.
use timestep_benches::plain_loop::PlainLoop;
use timestep_benches::{scene, warmed_stepper};
use timestep_integrators::{simulate, RunOptions};

const DT: f64 = 7e-5;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: loop_cost {plain|step|simulate} STEPS [SCENE]";
    let (Some(way), Some(steps)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let Ok(steps) = steps.parse::<usize>() else {
        eprintln!("{usage}: STEPS must be a whole number, got {steps}");
        std::process::exit(2);
    };
    let sc = scene(args.get(2).map_or("cloth-64", String::as_str));
    let (mut stepper, mut state) = warmed_stepper(&sc, "symplectic-euler", DT, 2);
    match way.as_str() {
        "plain" => {
            let mut plain = PlainLoop::new(&sc).unwrap_or_else(|e| panic!("{e}"));
            for _ in 0..steps {
                plain.step(&mut state, DT);
            }
        }
        "step" => {
            for _ in 0..steps {
                stepper
                    .step(&sc.system, &mut state, DT)
                    .unwrap_or_else(|e| panic!("{e}"));
            }
        }
        "simulate" => {
            let options = RunOptions::new(DT, state.t + steps as f64 * DT, Some(sc.energy_scale()));
            let summary = simulate(
                &sc.system,
                stepper.as_mut(),
                &mut state,
                &options,
                &mut |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{e}"));
            assert!(!summary.diverged() && summary.steps == steps, "{summary:?}");
        }
        other => {
            eprintln!("{usage}: unknown way {other}");
            std::process::exit(2);
        }
    }
    // Keep the result observable.
    println!(
        "{way} {steps} steps: x[0..3] of the last free particle = {:?}",
        state.position(sc.system.particle_count() - 1)
    );
}
