//! Linearized backward Euler on one scene with one linear-solver variant: 60 steps from rest
//! at dt = 1/60 s, timed by the process's CPU time (utime + stime from `/proc/self/stat`,
//! all threads) as well as wall time, so 1-thread variants can be compared on a loaded
//! machine. Prints the set-up and step costs and a checksum of the final state.
//!
//! `cargo run --release -p timestep-benches --example lbe_variants -- cloth-64 mixed 1`
//! (arguments: scene, `double` or `mixed`, threads, steps (default 60); docs/benchmarks.md runs the variants
//! interleaved, several rounds).
use std::time::Instant;
use timestep_benches::scene;
use timestep_integrators::{Integrator, LinearizedBackwardEuler};
use timestep_newton::FactorPrecision;

/// CPU seconds of this process so far (all threads), from `/proc/self/stat` (clock ticks of
/// 10 ms); `NaN` where that file is missing.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name in parentheses: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k).and_then(|f| f.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let precision = match args.get(1).map_or("double", String::as_str) {
        "double" => FactorPrecision::Double,
        "mixed" => FactorPrecision::Mixed,
        other => panic!("precision must be double or mixed, not {other}"),
    };
    let threads: usize = args
        .get(2)
        .map_or(Ok(1), |t| t.parse())
        .expect("threads: a whole number");
    let steps: usize = args
        .get(3)
        .map_or(Ok(60), |t| t.parse())
        .expect("steps: a whole number");
    let sc = scene(name);
    let method = LinearizedBackwardEuler {
        precision,
        threads,
        ..Default::default()
    };
    let (cpu0, wall0) = (cpu_seconds(), Instant::now());
    let mut stepper = method.init(&sc.system).expect("set-up");
    let (cpu1, wall1) = (cpu_seconds(), Instant::now());
    let mut state = sc.initial.clone();
    let dt = 1.0 / 60.0;
    for _ in 0..steps {
        stepper.step(&sc.system, &mut state, dt).expect("step");
    }
    let (cpu2, wall2) = (cpu_seconds(), Instant::now());
    let stats = stepper.stats();
    let checksum: f64 = state.x.iter().sum();
    let speed: f64 = state.v.iter().map(|v| v * v).sum::<f64>().sqrt();
    println!(
        "{name} {precision:?} threads {threads}: set-up {:.1} ms wall, {:.0} ms cpu; \
         step {:.2} ms wall, {:.2} ms cpu; factorizations {}, refinement steps {}, halvings {}, \
         sum x {checksum:.15e}, |v| {speed:.15e}",
        1e3 * (wall1 - wall0).as_secs_f64(),
        1e3 * (cpu1 - cpu0),
        1e3 * (wall2 - wall1).as_secs_f64() / steps as f64,
        1e3 * (cpu2 - cpu1) / steps as f64,
        stats.factorizations,
        stats.linear_iterations,
        stats.rejected_steps,
    );
}
