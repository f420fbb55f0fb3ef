//! The overhead of timestep against a plain hand-written loop, as ratios in one run on
//! cloth-64 at dt = 7e-5 s (symplectic Euler is stable there):
//! - `baseline/plain-loop/cloth-64`: symplectic Euler over flat arrays (`plain_loop.rs`);
//! - `step/symplectic-euler/cloth-64`: one `Stepper::step` of timestep's symplectic Euler;
//! - `run-loop/symplectic-euler/cloth-64`: per step of `simulate` (what `timestep run`
//!   times as `seconds`: divergence monitoring included), in runs of 1000 steps.
//!
//! Targets (issue #9): both timestep figures within 1.25x of the plain loop.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::Duration;
use timestep_benches::groups::baseline::{plain_loop_body, run_loop_body};
use timestep_benches::groups::step::step_body;
use timestep_benches::scene;

const SCENE: &str = "cloth-64";
const DT: f64 = 7e-5;
/// Steps per `simulate` call of the run-loop benchmark (as `timestep run --t-end 0.07`).
const RUN: u64 = 1000;

fn baseline(c: &mut Criterion) {
    let particles = scene(SCENE).system.particle_count() as u64;
    // Each group: one body from `timestep_benches::groups` (run once on cloth-4 by
    // `tests/bodies.rs`), all from the state 2 steps in.
    let bodies = [
        ("baseline", "plain-loop", plain_loop_body(SCENE, DT, 2)),
        (
            "step",
            "symplectic-euler",
            step_body(SCENE, "symplectic-euler", DT, 2),
        ),
        (
            "run-loop",
            "symplectic-euler",
            run_loop_body(SCENE, "symplectic-euler", DT, 2, RUN),
        ),
    ];
    for (group_name, id, mut body) in bodies {
        let mut group = c.benchmark_group(group_name);
        group
            .sample_size(20)
            .measurement_time(Duration::from_secs(5))
            .throughput(Throughput::Elements(particles));
        group.bench_function(BenchmarkId::new(id, SCENE), |b| b.iter_custom(&mut body));
        group.finish();
    }
}

criterion_group!(benches, baseline);
criterion_main!(benches);
