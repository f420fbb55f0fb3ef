//! Hands a [`Group`] to criterion: one `bench_function` per case, throughput in particles,
//! with full or quick measurement times.
use crate::case::Group;
use criterion::{Criterion, SamplingMode, Throughput};
use std::time::Duration;

/// Environment variable that selects the quick variant: short warm-up and measurement
/// (`TIMESTEP_BENCH_QUICK=1`; see docs/benchmarks.md).
pub const QUICK_ENV: &str = "TIMESTEP_BENCH_QUICK";

/// Environment variable restricting the scenes of the `step` and `at_stable_dt` groups to a
/// comma-separated list (`TIMESTEP_BENCH_SCENES=chain-16,cloth-16`); unset: the full set.
pub const SCENES_ENV: &str = "TIMESTEP_BENCH_SCENES";

/// True when the quick variant is selected.
pub fn quick() -> bool {
    std::env::var_os(QUICK_ENV).is_some_and(|v| !v.is_empty() && v != "0")
}

/// `full`, or the subset of it named in [`SCENES_ENV`] (in `full`'s order).
pub fn scenes(full: &[&'static str]) -> Vec<&'static str> {
    match std::env::var(SCENES_ENV) {
        Ok(list) if !list.trim().is_empty() => {
            let wanted: Vec<&str> = list.split(',').map(str::trim).collect();
            full.iter()
                .copied()
                .filter(|s| wanted.contains(s))
                .collect()
        }
        _ => full.to_vec(),
    }
}

/// Register and run every case of `group` with criterion; print what it skips.
pub fn bench_group(c: &mut Criterion, mut group: Group) {
    for s in &group.skipped {
        eprintln!("{}/{}: skipped ({})", group.name, s.id, s.reason);
    }
    let mut g = c.benchmark_group(group.name);
    g.sample_size(group.sample_size.max(10));
    if group.flat {
        g.sampling_mode(SamplingMode::Flat);
    }
    if quick() {
        g.warm_up_time(Duration::from_millis(200))
            .measurement_time(Duration::from_millis(500));
    } else {
        g.measurement_time(group.measurement);
    }
    for case in &mut group.cases {
        g.throughput(Throughput::Elements(case.particles));
        let id = case.id.clone();
        g.bench_function(id, |b| b.iter_custom(|iters| case.run(iters)));
    }
    g.finish();
}
