//! `step/{method}/{scene}`: one step of each method on chain-64 and cloth-16 ... cloth-128
//! (`timestep_benches::groups::step`, which says what is skipped and why).
use criterion::{criterion_group, criterion_main, Criterion};
use timestep_benches::groups::step;
use timestep_benches::harness::{bench_group, scenes};

fn step_cost(c: &mut Criterion) {
    bench_group(c, step::group(&scenes(&step::SCENES)));
}

criterion_group!(benches, step_cost);
criterion_main!(benches);
