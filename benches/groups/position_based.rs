//! The bodies of `benches/benches/position_based.rs`: projective dynamics' step under each
//! acceleration and its set-up, for the targets of docs/benchmarks.md, "Frame budget".
use crate::case::Body;
use crate::{bench_pool, scene, stepping_body, warmed};
use std::time::{Duration, Instant};
use timestep_integrators::{Acceleration, ConstraintOrder, Integrator, ProjectiveDynamics, Xpbd};
use timestep_kernels::Tethers;

/// One frame at 60 frames per second (s).
pub const FRAME: f64 = 1.0 / 60.0;

/// Time single steps of projective dynamics (`iterations`, `accelerate`) on `scene_name` at
/// one frame, from the state 2 steps in.
pub fn step_body(scene_name: &str, iterations: usize, accelerate: Acceleration) -> Body {
    let sc = scene(scene_name);
    let method = ProjectiveDynamics {
        iterations,
        accelerate,
    };
    let (stepper, start) = warmed(&sc, &method, FRAME, 2);
    stepping_body(sc.system, stepper, start, FRAME, None)
}

/// Time projective dynamics' set-up on `scene_name`: `init` (the pattern, the symbolic
/// analysis) and a first step with one plain iteration, which factors the matrix.
pub fn setup_body(scene_name: &str) -> Body {
    let sc = scene(scene_name);
    let method = ProjectiveDynamics {
        iterations: 1,
        accelerate: Acceleration::None,
    };
    Box::new(move |iters| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            let mut state = sc.initial.clone();
            let t0 = Instant::now();
            let mut stepper = method
                .init(&sc.system)
                .unwrap_or_else(|e| panic!("set-up: {e}"));
            stepper
                .step(&sc.system, &mut state, FRAME)
                .unwrap_or_else(|e| panic!("first step: {e}"));
            total += t0.elapsed();
            std::hint::black_box(&state);
        }
        total
    })
}

/// Time single XPBD substeps (1/600 s, one pass) in `order`, with or without tethers of slack
/// 1, inside a rayon pool of `threads` threads, from the state 2 steps in.
pub fn xpbd_body(
    scene_name: &str,
    order: ConstraintOrder,
    tethers: Option<f64>,
    threads: usize,
) -> Body {
    let sc = scene(scene_name);
    let method = Xpbd {
        order,
        tethers,
        ..Xpbd::default()
    };
    let pool = bench_pool(threads);
    let (stepper, start) = pool.install(|| warmed(&sc, &method, FRAME / 10.0, 2));
    stepping_body(sc.system, stepper, start, FRAME / 10.0, Some(pool))
}

/// Time the tether pass alone (slack 1) on `scene_name` inside a pool of `threads` threads,
/// each pass from the state after 60 plain XPBD substeps (1/600 s; restored untimed).
pub fn tether_pass_body(scene_name: &str, threads: usize) -> Body {
    let sc = scene(scene_name);
    let (_, stretched) = warmed(&sc, &Xpbd::default(), FRAME / 10.0, 60);
    let tethers = Tethers::new(&sc.initial.x, sc.system.particles().inverse_masses(), 1.0);
    let pool = bench_pool(threads);
    let mut x = stretched.x.clone();
    Box::new(move |iters| {
        pool.install(|| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                x.copy_from_slice(&stretched.x);
                let t0 = Instant::now();
                tethers.project(&mut x);
                total += t0.elapsed();
                std::hint::black_box(&x);
            }
            total
        })
    })
}
