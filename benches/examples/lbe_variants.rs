//! Linearized backward Euler on one scene with one linear-solver variant: 60 steps from rest
//! at dt = 1/60 s, timed by the process's CPU time (utime + stime from `/proc/self/stat`,
//! all threads) as well as wall time, so 1-thread variants can be compared on a loaded
//! machine. Prints the set-up and step costs and a checksum of the final state.
//!
//! `cargo run --release -p timestep-benches --example lbe_variants -- cloth-64 mixed 1`
//! (arguments: scene, `double`, `mixed` or `auto`, threads, steps (default 60), `lagged` or
//! `fresh` (default) factorizations across steps, settling steps (default 0: from rest; else
//! the timed steps start from the state after that many default steps, e.g. 600 for a cloth
//! that has come nearly to rest); docs/benchmarks.md runs the variants
//! interleaved, several rounds).
use std::time::Instant;
use timestep_benches::{cpu_seconds, scene};
use timestep_integrators::{Integrator, LinearizedBackwardEuler};
use timestep_newton::FactorPrecision;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let precision = match args.get(1).map_or("double", String::as_str) {
        "double" => FactorPrecision::Double,
        "mixed" => FactorPrecision::Mixed,
        "auto" => FactorPrecision::Auto,
        other => panic!("precision must be double, mixed or auto, not {other}"),
    };
    let threads: usize = args
        .get(2)
        .map_or(Ok(1), |t| t.parse())
        .expect("threads: a whole number");
    let steps: usize = args
        .get(3)
        .map_or(Ok(60), |t| t.parse())
        .expect("steps: a whole number");
    let lagged = match args.get(4).map_or("fresh", String::as_str) {
        "fresh" => false,
        "lagged" => true,
        other => panic!("reuse must be fresh or lagged, not {other}"),
    };
    let settle: usize = args
        .get(5)
        .map_or(Ok(0), |t| t.parse())
        .expect("settling steps: a whole number");
    let sc = scene(name);
    let dt = 1.0 / 60.0;
    let mut state = sc.initial.clone();
    if settle > 0 {
        let mut settler = LinearizedBackwardEuler::default()
            .init(&sc.system)
            .expect("set-up");
        for _ in 0..settle {
            settler
                .step(&sc.system, &mut state, dt)
                .expect("settling step");
        }
    }
    let start_speed: f64 = state.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let method = LinearizedBackwardEuler {
        precision,
        threads,
        lagged,
        ..Default::default()
    };
    let (cpu0, wall0) = (cpu_seconds(), Instant::now());
    let mut stepper = method.init(&sc.system).expect("set-up");
    let (cpu1, wall1) = (cpu_seconds(), Instant::now());
    for _ in 0..steps {
        stepper.step(&sc.system, &mut state, dt).expect("step");
    }
    let (cpu2, wall2) = (cpu_seconds(), Instant::now());
    let stats = stepper.stats();
    let checksum: f64 = state.x.iter().sum();
    let speed: f64 = state.v.iter().map(|v| v * v).sum::<f64>().sqrt();
    println!(
        "{name} {precision:?} threads {threads} lagged {lagged} settled {settle} \
         (max |v_i| {start_speed:.2e} m/s): set-up {:.1} ms wall, {:.0} ms cpu; \
         step {:.2} ms wall, {:.2} ms cpu; factorizations {}, linear iterations {}, CG failures {}, halvings {}, \
         sum x {checksum:.15e}, |v| {speed:.15e}",
        1e3 * (wall1 - wall0).as_secs_f64(),
        1e3 * (cpu1 - cpu0),
        1e3 * (wall2 - wall1).as_secs_f64() / steps as f64,
        1e3 * (cpu2 - cpu1) / steps as f64,
        stats.factorizations,
        stats.linear_iterations,
        stats.refactorizations,
        stats.rejected_steps,
    );
}
