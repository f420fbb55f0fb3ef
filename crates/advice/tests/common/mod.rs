//! Scenes and measurements shared by the advice tests.
#![allow(dead_code)]
use std::time::Instant;
use timestep_integrators::by_name;
use timestep_scenes::{builtin, Scene};

/// The stiff-spring cloth of docs/stability.md: cloth-16 with the interior structural spring
/// between particles 119 and 120 at stiffness `k` (docs/stability.md: 5e5 N/m, 100x the rest).
pub fn stiff_spring_cloth(k: f64) -> Scene {
    let mut scene = builtin("cloth-16").unwrap();
    let idx = stiff_spring(&scene);
    scene.springs[idx].k = k;
    scene.system = scene.build_system().unwrap();
    scene
}

/// Index of the spring 119-120 in `Scene::springs`.
pub fn stiff_spring(scene: &Scene) -> usize {
    scene
        .springs
        .iter()
        .position(|s| (s.i, s.j) == (119, 120) || (s.i, s.j) == (120, 119))
        .expect("structural spring 119-120")
}

/// Wall time (s) of one run of `method` stepping `substeps` equal steps per `frame` for the
/// frames of 1 s, per simulated second, set-up not timed.
fn one_run_cost(scene: &Scene, method: &str, substeps: usize, frame: f64) -> f64 {
    let frames = (1.0 / frame).round().max(1.0) as usize;
    let dt = frame / substeps as f64;
    let m = by_name(method).unwrap();
    let mut stepper = m.init(&scene.system).unwrap();
    let mut state = scene.initial.clone();
    let start = Instant::now();
    for _ in 0..frames * substeps {
        stepper.step(&scene.system, &mut state, dt).unwrap();
    }
    let seconds = start.elapsed().as_secs_f64();
    assert!(state.is_finite(), "{method} x {substeps} blew up");
    seconds / (frames as f64 * frame)
}

/// The cost per simulated second of each `(method, substeps)`, runs interleaved
/// (`rounds` rounds of one run each), the fastest run of each: a slow spell of a shared
/// machine then slows every candidate alike, and the minimum drops the interrupted runs.
pub fn measured_costs(
    scene: &Scene,
    runs: &[(&str, usize)],
    frame: f64,
    rounds: usize,
) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; runs.len()];
    for _ in 0..rounds {
        for (b, &(method, substeps)) in best.iter_mut().zip(runs) {
            *b = b.min(one_run_cost(scene, method, substeps, frame));
        }
    }
    best
}
