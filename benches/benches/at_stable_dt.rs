//! `at_stable_dt/{method}/{scene}/dt=...`: 1 s of simulation at 0.9 x each method's measured
//! stable dt (`timestep_benches::groups::at_stable_dt`); limits in target/criterion/stable-dt.json.
use criterion::{criterion_group, criterion_main, Criterion};
use timestep_benches::groups::at_stable_dt;
use timestep_benches::harness::{bench_group, scenes};

fn at_stable_dt(c: &mut Criterion) {
    let json = at_stable_dt::default_json_path();
    let group = at_stable_dt::group(&scenes(&at_stable_dt::SCENES), &json);
    eprintln!("stable dt limits written to {}", json.display());
    bench_group(c, group);
}

criterion_group!(benches, at_stable_dt);
criterion_main!(benches);
