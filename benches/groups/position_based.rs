//! The bodies of `benches/benches/position_based.rs`: projective dynamics' step under each
//! acceleration and its set-up, for the targets of docs/benchmarks.md, "Frame budget".
use crate::case::Body;
use crate::{scene, time_steps, warmed};
use std::time::{Duration, Instant};
use timestep_integrators::{Acceleration, Integrator, ProjectiveDynamics};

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
    let (mut stepper, start) = warmed(&sc, &method, FRAME, 2);
    let (mut state, mut taken) = (start.clone(), 0);
    Box::new(move |iters| {
        time_steps(
            stepper.as_mut(),
            &sc.system,
            &start,
            &mut state,
            &mut taken,
            FRAME,
            iters,
        )
    })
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
