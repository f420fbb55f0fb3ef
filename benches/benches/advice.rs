//! `advice-frame/{recommended-METHOD-xK, symplectic-euler-xK, linearized-backward-euler-x1}/cloth-16`:
//! one 1/60 s frame of cloth-16 stepped as
//! `timestep advise` recommends it, against the two it must beat (docs/advice.md): symplectic
//! Euler at the substeps of its measured limit and one linearized-backward-Euler step. The
//! advice is made once, untimed, before the group; speed is shown here, never by a timed test.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::Duration;
use timestep_advice::{advise, AdviceOptions, Candidate};
use timestep_benches::groups::step::step_body;
use timestep_benches::scene;

const SCENE: &str = "cloth-16";

/// The candidate of `method` in the advice.
fn candidate<'a>(candidates: &'a [Candidate], method: &str) -> &'a Candidate {
    candidates
        .iter()
        .find(|c| c.method == method)
        .unwrap_or_else(|| panic!("no candidate {method}"))
}

fn advice_frame(c: &mut Criterion) {
    let sc = scene(SCENE);
    let particles = sc.system.particle_count() as u64;
    let advice = advise(&sc, &AdviceOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", advice.recommendation_line());
    let best = advice
        .recommendation()
        .expect("a recommendation on cloth-16");
    let mut runs = vec![("recommendation", best)];
    for method in ["symplectic-euler", "linearized-backward-euler"] {
        runs.push((method, candidate(&advice.candidates, method)));
    }
    let mut group = c.benchmark_group("advice-frame");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements(particles));
    for (label, cand) in runs {
        let id = match label {
            "recommendation" => format!("recommended-{}-x{}", cand.method, cand.substeps),
            _ => format!("{}-x{}", cand.method, cand.substeps),
        };
        let mut steps = step_body(SCENE, cand.method, cand.dt, 2);
        let substeps = cand.substeps as u64;
        group.bench_function(BenchmarkId::new(id, SCENE), |b| {
            b.iter_custom(|frames| steps(frames * substeps))
        });
    }
    group.finish();
}

criterion_group!(benches, advice_frame);
criterion_main!(benches);
