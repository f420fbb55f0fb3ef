//! `dt_limit/{method}/{scene}`: the time to find a method's stable dt limit on a scene, as
//! `timestep dt-limit --method M` does (mode analysis, prediction, bisection).
use crate::case::{Case, Group};
use crate::scene;
use std::time::{Duration, Instant};
use timestep_integrators::{by_name, method_names};
use timestep_stability::{dt_limits, MeasureOptions};

/// Scene of the full run.
pub const SCENE: &str = "cloth-16";

/// The `dt_limit` group: every method on `scene_name`.
pub fn group(scene_name: &str) -> Group {
    let particles = scene(scene_name).system.particle_count() as u64;
    let cases = method_names()
        .into_iter()
        .map(|method| {
            let name = scene_name.to_string();
            Case::new(format!("{method}/{scene_name}"), particles, move || {
                let sc = scene(&name);
                let methods = vec![by_name(method).unwrap_or_else(|e| panic!("{e}"))];
                Box::new(move |iters| {
                    let t0 = Instant::now();
                    for _ in 0..iters {
                        let report =
                            dt_limits(&sc, &methods, &MeasureOptions::default(), &|_, _| {})
                                .unwrap_or_else(|e| {
                                    panic!("dt limit of {method} on {}: {e}", sc.name)
                                });
                        std::hint::black_box(report);
                    }
                    t0.elapsed()
                })
            })
        })
        .collect();
    Group {
        name: "dt_limit",
        cases,
        skipped: Vec::new(),
        sample_size: 10,
        measurement: Duration::from_secs(30),
        flat: true,
    }
}
