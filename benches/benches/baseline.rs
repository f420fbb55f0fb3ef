//! The overhead of timestep against a plain hand-written loop, as ratios in one run on
//! cloth-64 at dt = 7e-5 s (symplectic Euler is stable there):
//! - `baseline/plain-loop/cloth-64`: symplectic Euler over flat arrays (`plain_loop.rs`);
//! - `step/symplectic-euler/cloth-64`: one `Stepper::step` of timestep's symplectic Euler;
//! - `run-loop/symplectic-euler/cloth-64`: per step of `simulate` (what `timestep run`
//!   times as `seconds`: divergence monitoring included), in runs of 1000 steps.
//!
//! Targets (issue #9): both timestep figures within 1.25x of the plain loop.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::{Duration, Instant};
use timestep_benches::groups::step::step_body;
use timestep_benches::plain_loop::PlainLoop;
use timestep_benches::{scene, warmed_stepper, RESTART};
use timestep_integrators::{simulate, RunOptions};

const SCENE: &str = "cloth-64";
const DT: f64 = 7e-5;
/// Steps per `simulate` call of the run-loop benchmark (as `timestep run --t-end 0.07`).
const RUN: u64 = 1000;

fn baseline(c: &mut Criterion) {
    let cloth = scene(SCENE);
    let particles = cloth.system.particle_count() as u64;
    let (mut stepper, start) = warmed_stepper(&cloth, "symplectic-euler", DT, 2);

    let mut group = c.benchmark_group("baseline");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(particles));
    let mut plain = PlainLoop::new(&cloth).expect("cloth is springs, damping and gravity");
    let (mut state, mut taken) = (start.clone(), 0usize);
    group.bench_function(BenchmarkId::new("plain-loop", SCENE), |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if taken.is_multiple_of(RESTART) {
                    state.clone_from(&start);
                }
                let t0 = Instant::now();
                plain.step(&mut state, DT);
                total += t0.elapsed();
                taken += 1;
            }
            total
        })
    });
    group.finish();

    let mut group = c.benchmark_group("step");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(particles));
    // The same body as the `step` group's (`groups::step::step_body`), warmed up the same way.
    let mut body = step_body(SCENE, "symplectic-euler", DT, 2);
    group.bench_function(BenchmarkId::new("symplectic-euler", SCENE), |b| {
        b.iter_custom(&mut body)
    });
    group.finish();

    let mut group = c.benchmark_group("run-loop");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(particles));
    let mut state = start.clone();
    group.bench_function(BenchmarkId::new("symplectic-euler", SCENE), |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let n = left.min(RUN);
                state.clone_from(&start);
                stepper.reset();
                let options =
                    RunOptions::new(DT, start.t + n as f64 * DT, Some(cloth.energy_scale()));
                let t0 = Instant::now();
                let summary = simulate(
                    &cloth.system,
                    stepper.as_mut(),
                    &mut state,
                    &options,
                    &mut |_, _| {},
                )
                .unwrap_or_else(|e| panic!("run loop: {e}"));
                total += t0.elapsed();
                assert!(!summary.diverged(), "symplectic Euler diverged at {DT} s");
                left -= n;
            }
            total
        })
    });
    group.finish();
}

criterion_group!(benches, baseline);
criterion_main!(benches);
