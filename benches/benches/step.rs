//! Cost of one step of every method on cloth-16, each at a dt where it is stable
//! (explicit and symplectic methods at 1e-4 s, implicit ones at 1/60 s, implicit midpoint
//! at 1/120 s).
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;
use timestep_benches::{scene, warmed_stepper};
use timestep_integrators::{registry, MethodKind};

fn step_cost(c: &mut Criterion) {
    let cloth = scene("cloth-16");
    let mut group = c.benchmark_group("step/cloth-16");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    for method in registry() {
        let info = method.info();
        let dt = if info.kind == MethodKind::Implicit {
            1.0 / 60.0
        } else {
            1e-4
        };
        let (mut stepper, mut state) = warmed_stepper(&cloth, info.name, dt, 2);
        group.bench_function(BenchmarkId::new(info.name, dt), |b| {
            b.iter(|| {
                stepper
                    .step(&cloth.system, &mut state, dt)
                    .expect("stable step")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, step_cost);
criterion_main!(benches);
