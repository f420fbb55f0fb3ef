//! The bodies of `benches/benches/baseline.rs`: the plain hand-written loop and timestep's
//! run loop (`simulate`), per step, so `tests/bodies.rs` can run them once on a small scene.
use crate::case::Body;
use crate::plain_loop::PlainLoop;
use crate::{scene, warmed_stepper, RESTART};
use std::time::{Duration, Instant};
use timestep_integrators::{simulate, RunOptions};

/// Time single steps of the plain loop (`plain_loop.rs`) on `scene_name` at `dt` from the
/// state `warmup` symplectic Euler steps in, restarting from it every [`RESTART`] steps.
pub fn plain_loop_body(scene_name: &str, dt: f64, warmup: usize) -> Body {
    let sc = scene(scene_name);
    let (_, start) = warmed_stepper(&sc, "symplectic-euler", dt, warmup);
    let mut plain = PlainLoop::new(&sc).unwrap_or_else(|e| {
        panic!("{scene_name}: the plain loop needs springs, damping, gravity: {e}")
    });
    let (mut state, mut taken) = (start.clone(), 0usize);
    Box::new(move |iters| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            if taken.is_multiple_of(RESTART) {
                state.clone_from(&start);
            }
            let t0 = Instant::now();
            plain.step(&mut state, dt);
            total += t0.elapsed();
            taken += 1;
        }
        total
    })
}

/// Time `simulate` of `method` on `scene_name` at `dt` (what `timestep run` times as
/// `seconds`: divergence monitoring included) per step, in runs of `run` steps from the
/// state `warmup` steps in (the restart between runs is not timed). Panics if a run
/// diverges: the figure is for a stable run.
pub fn run_loop_body(
    scene_name: &str,
    method: &'static str,
    dt: f64,
    warmup: usize,
    run: u64,
) -> Body {
    let sc = scene(scene_name);
    let (mut stepper, start) = warmed_stepper(&sc, method, dt, warmup);
    let mut state = start.clone();
    let energy_scale = Some(sc.energy_scale());
    Box::new(move |iters| {
        let mut total = Duration::ZERO;
        let mut left = iters;
        while left > 0 {
            let n = left.min(run);
            state.clone_from(&start);
            stepper.reset();
            let options = RunOptions::new(dt, start.t + n as f64 * dt, energy_scale);
            let t0 = Instant::now();
            let summary = simulate(
                &sc.system,
                stepper.as_mut(),
                &mut state,
                &options,
                &mut |_, _| {},
            )
            .unwrap_or_else(|e| panic!("run loop: {e}"));
            total += t0.elapsed();
            assert!(
                !summary.diverged(),
                "{method} diverged at {dt} s: {summary:?}"
            );
            assert_eq!(summary.steps as u64, n, "{method}: steps of the run");
            left -= n;
        }
        total
    })
}
