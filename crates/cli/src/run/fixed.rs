//! `timestep run` at a fixed dt: its flags checked against the scene, the run, its progress
//! bar and the frames it writes.
use super::args::RunArgs;
use super::inputs::{flag_or_scene, frame_writer, run_error, t_end};
use super::json::{stable_dt_hint, Outcome, RunJson, Stepped};
use super::progress::ProgressLine;
use super::step_clock::StepClock;
use crate::output::FrameWriter;
use anyhow::{bail, Context, Result};
use std::time::Instant;
use timestep_integrators::{
    by_name_configured, pair_names, step_count, EnergyLedger, Integrator, IntegratorError,
    Observation, Schedule,
};
use timestep_precision::run_scene;
use timestep_scenes::Scene;

/// `timestep run` with a method at a fixed dt.
pub fn run_fixed(args: &RunArgs, scene: &Scene) -> Result<Outcome> {
    if args.rtol.is_some() || args.atol.is_some() {
        let flag = if args.rtol.is_some() {
            "--rtol"
        } else {
            "--atol"
        };
        let e = IntegratorError::NotAdaptive {
            name: args.method.clone(),
            pairs: pair_names().join(", "),
        };
        bail!("{flag}: {e}");
    }
    let dt = flag_or_scene("--dt", args.dt()?, scene.dt)?.with_context(|| {
        format!(
            "--dt is required: scene '{}' gives no default dt",
            scene.name
        )
    })?;
    let t_end = t_end(args, scene)?;
    let integrator =
        by_name_configured(&args.method, &args.method_settings()).context("--method")?;
    crate::work::run_steps(
        scene.initial.t,
        t_end,
        dt,
        integrator.iterations(),
        args.work.max_steps,
    )?;
    let mut writer = match &args.out {
        Some(path) => Some(frame_writer(path, args, scene)?),
        None => None,
    };
    let threads = xpbd_threads(integrator.as_ref());
    let (method, frames) = (integrator.as_ref(), writer.as_mut());
    let run = move || {
        execute(
            scene,
            method,
            dt,
            t_end,
            frames.map(|w| (w, args.every())),
            true,
            args.work.max_steps,
        )
    };
    let mut result = match threads {
        // xpbd's kernels split large colours across the pool they run in: N threads.
        Some(threads) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .context("--threads: the thread pool")?;
            pool.install(run)?
        }
        None => run()?,
    };
    result.out = writer.map(FrameWriter::finish).transpose()?;
    result.options.threads = result.options.threads.or(args.threads);
    result.print(args.json)?;
    Ok(Outcome::of(&result, args.allow_divergence, || {
        stable_dt_hint(&args.scene, scene, integrator.as_ref())
    }))
}

/// Threads of xpbd's run when it runs without `--threads` (docs/methods.md, "XPBD").
pub const XPBD_DEFAULT_THREADS: usize = 2;

/// The threads of the pool an xpbd run gets (`--threads`, else [`XPBD_DEFAULT_THREADS`]);
/// `None` for every other method.
fn xpbd_threads(integrator: &dyn Integrator) -> Option<usize> {
    integrator
        .constraint_order()
        .map(|_| integrator.threads().unwrap_or(XPBD_DEFAULT_THREADS))
}

/// Run `scene` with `method` and return the JSON result (and write `out` if given); with
/// `progress`, the progress line of a long run on a terminal's stderr.
pub fn execute(
    scene: &Scene,
    integrator: &dyn Integrator,
    dt: f64,
    t_end: f64,
    mut writer: Option<(&mut FrameWriter, usize)>,
    progress: bool,
    max_steps: usize,
) -> Result<RunJson> {
    let system = &scene.system;
    // The run checks dt and the step count itself (`planned_steps`); this is its count.
    let planned = step_count(t_end - scene.initial.t, dt);
    system
        .validate_state(&scene.initial)
        .context("initial state")?;
    let clock = StepClock::new(scene.initial.t, dt, t_end);
    let mut line = ProgressLine::new(progress, scene.initial.t, t_end);
    let mut ledger = EnergyLedger::for_order(system, integrator.order());
    // The ledger's own evaluations are timed apart and left out of `seconds`. It takes each
    // state's energy (and, from symplectic Euler, the damping power) from the run's
    // `ObservedEnergy`, so for the trapezoid rule it makes no pass of its own over the forces.
    let mut ledger_seconds = 0.0;
    let run = run_scene(
        scene,
        integrator,
        Schedule::Fixed { dt },
        t_end,
        max_steps,
        &mut |o, s, seen| {
            let (Observation::Step(k), Some(seen)) = (o, seen) else {
                return;
            };
            let ledger_start = Instant::now();
            ledger.observe_with(system, s, seen.energy, seen.damping_power);
            ledger_seconds += ledger_start.elapsed().as_secs_f64();
            if let Some((w, every)) = writer.as_mut() {
                if k % *every == 0 || k == planned {
                    w.write(k, clock.time(k), s, seen.energy);
                }
            }
            line.tick(k, clock.time(k));
        },
    )
    .map_err(|e| run_error(e, integrator, scene))?;
    let seconds = run.seconds - ledger_seconds;
    line.finish();
    if let Some((w, every)) = writer {
        // The last finite state, if the run stopped early and it was not written yet.
        let steps = run.summary.steps();
        if steps < planned && steps % every != 0 {
            w.write(
                steps,
                clock.time(steps),
                &run.state,
                run.summary.energy_final(),
            );
        }
    }
    Ok(RunJson::new(
        scene,
        integrator,
        run,
        &ledger,
        t_end,
        seconds,
        Stepped::Fixed(dt),
    ))
}
