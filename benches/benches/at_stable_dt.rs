//! `at_stable_dt/{method}/{scene}/dt=...`: 1 s of simulation at 0.9 x each method's measured
//! stable dt (`timestep_benches::groups::at_stable_dt`); limits in target/criterion/stable-dt.json,
//! reused while its key matches, so `-- --list` and filtered runs start in seconds.
use criterion::{criterion_group, criterion_main, Criterion};
use timestep_benches::groups::at_stable_dt;
use timestep_benches::harness::{bench_group, scenes};

fn at_stable_dt(c: &mut Criterion) {
    let json = at_stable_dt::default_json_path();
    let scenes = scenes(&at_stable_dt::SCENES);
    let key = at_stable_dt::StableDtKey::of(&scenes);
    let reused = at_stable_dt::cached_limits(&json, &key).is_some();
    let group = at_stable_dt::group(&scenes, &json);
    if reused {
        eprintln!(
            "stable dt limits reused from {} (its key matches)",
            json.display()
        );
    } else {
        eprintln!(
            "stable dt limits measured and written to {}",
            json.display()
        );
    }
    bench_group(c, group);
}

criterion_group!(benches, at_stable_dt);
criterion_main!(benches);
