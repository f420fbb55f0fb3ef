//! Cost of one step of every method on cloth-16, each at a dt where it is stable
//! (explicit and symplectic methods at 1e-4 s, implicit ones at 1/60 s, implicit midpoint
//! at 1/120 s).
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;
use timestep_benches::{scene, time_steps, warmed_stepper};
use timestep_integrators::{registry, MethodKind};

fn step_cost(c: &mut Criterion) {
    let cloth = scene("cloth-16");
    let mut group = c.benchmark_group("step/cloth-16");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    for method in registry() {
        let info = method.info();
        // Implicit midpoint is not stable on cloth-16 at 1/60 s (docs/methods.md): 1/120 s.
        let dt = match (info.kind, info.name) {
            (_, "implicit-midpoint") => 1.0 / 120.0,
            (MethodKind::Implicit, _) => 1.0 / 60.0,
            _ => 1e-4,
        };
        let (mut stepper, start) = warmed_stepper(&cloth, info.name, dt, 2);
        let (mut state, mut taken) = (start.clone(), 0);
        group.bench_function(BenchmarkId::new(info.name, dt), |b| {
            b.iter_custom(|iters| {
                time_steps(
                    stepper.as_mut(),
                    &cloth.system,
                    &start,
                    &mut state,
                    &mut taken,
                    dt,
                    iters,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, step_cost);
criterion_main!(benches);
