//! `dt_limit/{method}/cloth-16`: the time to find each method's stable dt limit
//! (`timestep_benches::groups::dt_limit`).
use criterion::{criterion_group, criterion_main, Criterion};
use timestep_benches::groups::dt_limit;
use timestep_benches::harness::bench_group;

fn dt_limit(c: &mut Criterion) {
    bench_group(c, dt_limit::group(dt_limit::SCENE));
}

criterion_group!(benches, dt_limit);
criterion_main!(benches);
