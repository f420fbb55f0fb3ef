//! `timestep run` with an embedded pair (bs3, dopri5, tsit5): error-controlled steps, frames at
//! exact times by dense output, the stiffness message with a suggestion.
use super::args::RunArgs;
use super::inputs::{flag_or_scene, frame_writer, run_error, t_end};
use super::json::{stable_dt_hint, Outcome, RunJson, Stepped};
use super::progress::ProgressLine;
use anyhow::{bail, Context, Result};
use std::time::Instant;
use timestep_integrators::{
    by_name_configured, AdaptiveSchedule, EnergyLedger, ExplicitRk, Integrator, Observation,
    Schedule, ScheduledSummary, StiffnessReport, Tolerances,
};
use timestep_precision::run_scene;
use timestep_scenes::Scene;

/// Default relative tolerance (scipy's and OrdinaryDiffEq's default).
pub const DEFAULT_RTOL: f64 = 1e-3;
/// Default absolute tolerance (m, m/s; scipy's and OrdinaryDiffEq's default).
pub const DEFAULT_ATOL: f64 = 1e-6;

/// The tolerances of the flags (each checked when parsed), else the defaults.
pub fn tolerances(rtol: Option<f64>, atol: Option<f64>) -> Result<Tolerances> {
    let (rtol, atol) = (rtol.unwrap_or(DEFAULT_RTOL), atol.unwrap_or(DEFAULT_ATOL));
    Ok(Tolerances::new(rtol, atol)?)
}

/// The stiffness message and its suggestion (its numbers as `run --json`'s `stiffness` field
/// has recorded them since issue 19, in the integrators' own notation, left as they are): the fixed-step stable dt that
/// `timestep-stability` predicts for the pair on this scene, and an implicit method.
fn stiffness_message(scene: &Scene, rk: &ExplicitRk, found: &StiffnessReport) -> String {
    let predicted = timestep_stability::analyse(scene).ok().and_then(|a| {
        let dt = timestep_stability::predicted_dt(rk, a.omega_max, a.zeta).ok()?;
        Some((dt.value()?, a.omega_max))
    });
    let limit = match predicted {
        Some((dt, w)) => format!(
            "timestep-stability predicts {} stable below dt = {dt:.3e} s on this scene (fastest mode {w:.4e} rad/s; `timestep dt-limit --scene {} --method {}`)",
            rk.tableau.name, scene.name, rk.tableau.name
        ),
        None => "no stable-dt prediction for this scene".to_string(),
    };
    format!(
        "{found}. {limit}; an implicit method steps past that limit: try --method linearized-backward-euler (or backward-euler) with --dt at the frame time"
    )
}

/// The stiffness message of an error-controlled run whose stiffness test fired.
fn stiffness(summary: &ScheduledSummary, scene: &Scene, rk: &ExplicitRk) -> Option<String> {
    match summary {
        ScheduledSummary::Adaptive(a) => a.stiffness.as_ref(),
        ScheduledSummary::Fixed(_) => None,
    }
    .map(|found| stiffness_message(scene, rk, found))
}

/// `timestep run --method <pair>`.
pub fn run_pair(args: &RunArgs, scene: &Scene, rk: ExplicitRk) -> Result<Outcome> {
    // --tangent and --linear-solver do not apply: the registry says so in its own words.
    by_name_configured(&args.method, &args.method_settings()).context("--method")?;
    let tol = tolerances(args.rtol, args.atol)?;
    let t_end = t_end(args, scene)?;
    let dt = flag_or_scene("--dt", args.dt()?, scene.dt)?;
    let mut writer = match &args.out {
        Some(path) => Some(frame_writer(path, args, scene)?),
        None => None,
    };
    let system = &scene.system;
    system
        .validate_state(&scene.initial)
        .context("initial state")?;
    let frame_interval = dt.map(|dt| args.frame_interval(dt));
    let schedule = AdaptiveSchedule {
        initial_dt: dt,
        frame_interval: frame_interval.filter(|_| writer.is_some()),
        ..AdaptiveSchedule::new(tol)
    };
    let frames = schedule.frame_interval.is_some();
    let mut ledger = EnergyLedger::for_order(system, rk.order());
    let mut ledger_seconds = 0.0;
    let every = args.every();
    let mut last_written = None;
    let mut line = ProgressLine::new(true, scene.initial.t, t_end);
    let run = run_scene(
        scene,
        &rk,
        Schedule::Adaptive(schedule),
        t_end,
        args.work.max_steps,
        &mut |o, s, _| match o {
            Observation::Step(k) => {
                line.tick(k, s.t);
                let ledger_start = Instant::now();
                ledger.observe(system, s);
                ledger_seconds += ledger_start.elapsed().as_secs_f64();
                // Without frame times, every K-th accepted step as a fixed-step run writes.
                if !frames && k % every == 0 {
                    if let Some(w) = writer.as_mut() {
                        w.write(k, s.t, s, system.total_energy(s));
                        last_written = Some(k);
                    }
                }
            }
            Observation::Frame(j) => {
                if let Some(w) = writer.as_mut() {
                    w.write(j, s.t, s, system.total_energy(s));
                }
            }
        },
    )
    .map_err(|e| run_error(e, &rk, scene))?;
    line.finish();
    let seconds = run.seconds - ledger_seconds;
    let (k, failure) = (run.summary.steps(), run.summary.failure().cloned());
    if let (0, Some(failure), false) = (k, &failure, args.json) {
        // Nothing was accepted: the failure is the whole story, and `--out` gets nothing
        // (the writer, dropped unfinished, removes what it began).
        drop(writer);
        bail!("{failure}");
    }
    let mut out = None;
    if let Some(mut w) = writer {
        // The last state when it was not written (no frame grid, or the run stopped early).
        if (!frames && last_written != Some(k)) || (frames && failure.is_some()) {
            w.write(k, run.state.t, &run.state, run.summary.energy_final());
        }
        out = Some(w.finish()?);
    }
    let stepped = Stepped::Adaptive(tol, stiffness(&run.summary, scene, &rk));
    let mut result = RunJson::new(scene, &rk, run, &ledger, t_end, seconds, stepped);
    result.out = out;
    result.options.threads = result.options.threads.or(args.threads);
    result.print(args.json)?;
    Ok(Outcome::of(&result, args.allow_divergence, || {
        stable_dt_hint(&args.scene, scene, &rk)
    }))
}
