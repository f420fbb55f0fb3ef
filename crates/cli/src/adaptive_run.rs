//! `timestep run` with an embedded pair (bs3, dopri5, tsit5): error-controlled steps, frames at
//! exact times by dense output, the stiffness message with a suggestion.
use crate::run::{frame_writer, print_summary, RunArgs, RunJson};
use anyhow::{bail, Context, Result};
use std::time::Instant;
use timestep_integrators::{
    by_name_configured, simulate_adaptive, AdaptiveOptions, EnergyLedger, ExplicitRk, Integrator,
    Observation, StiffnessReport, Tolerances,
};
use timestep_scenes::Scene;

/// Default relative tolerance (scipy's and OrdinaryDiffEq's default).
pub const DEFAULT_RTOL: f64 = 1e-3;
/// Default absolute tolerance (m, m/s; scipy's and OrdinaryDiffEq's default).
pub const DEFAULT_ATOL: f64 = 1e-6;

/// Checked tolerances from the flags, each error naming its flag.
pub fn tolerances(rtol: Option<f64>, atol: Option<f64>) -> Result<Tolerances> {
    let (rtol, atol) = (rtol.unwrap_or(DEFAULT_RTOL), atol.unwrap_or(DEFAULT_ATOL));
    Tolerances::new(rtol, 1.0).context("--rtol")?;
    Tolerances::new(1.0, atol).context("--atol")?;
    Ok(Tolerances::new(rtol, atol)?)
}

/// The stiffness message and its suggestion: the fixed-step stable dt that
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

/// `timestep run --method <pair>`.
pub fn run_pair(args: &RunArgs, scene: &Scene, rk: ExplicitRk) -> Result<()> {
    // --tangent, --linear-solver and --threads do not apply: the registry says so in its own
    // words.
    by_name_configured(&args.method, &args.method_settings()).context("--method")?;
    let tol = tolerances(args.rtol, args.atol)?;
    let t_end = crate::run::positive("--t-end", args.t_end.unwrap_or(scene.t_end))?;
    let dt = match args.dt.or(scene.dt) {
        Some(dt) => Some(crate::run::positive("--dt", dt)?),
        None => None,
    };
    let mut writer = match &args.out {
        Some(path) => Some(frame_writer(path, args.format, scene)?),
        None => None,
    };
    let system = &scene.system;
    system
        .validate_state(&scene.initial)
        .context("initial state")?;
    let passive = system.is_passive();
    let energy_scale = passive.then(|| scene.energy_scale());
    let frame_interval = dt.map(|dt| dt * args.every as f64);
    let options = AdaptiveOptions {
        initial_dt: dt,
        frame_interval: frame_interval.filter(|_| writer.is_some()),
        max_steps: args.work.max_steps,
        ..AdaptiveOptions::new(tol, t_end, energy_scale)
    };
    let mut state = scene.initial.clone();
    let mut ledger = EnergyLedger::for_order(system, rk.order());
    let mut ledger_seconds = 0.0;
    let every = args.every;
    let mut last_written = None;
    let start = Instant::now();
    let summary = simulate_adaptive(system, &rk, &mut state, &options, &mut |o, s| {
        match o {
            Observation::Step(k) => {
                let ledger_start = Instant::now();
                ledger.observe(system, s);
                ledger_seconds += ledger_start.elapsed().as_secs_f64();
                // Without frame times, every K-th accepted step as a fixed-step run writes.
                if options.frame_interval.is_none() && k % every == 0 {
                    if let Some(w) = writer.as_mut() {
                        w.write(k, s, system.total_energy(s));
                        last_written = Some(k);
                    }
                }
            }
            Observation::Frame(j) => {
                if let Some(w) = writer.as_mut() {
                    w.write(j, s, system.total_energy(s));
                }
            }
        }
    })
    .with_context(|| format!("running {} on {}", rk.tableau.name, scene.name))?;
    let seconds = start.elapsed().as_secs_f64() - ledger_seconds;
    if let Some(mut w) = writer {
        // The last state when it was not written (no frame grid, or the run stopped early).
        let k = summary.accepted_steps;
        if (options.frame_interval.is_none() && last_written != Some(k))
            || (options.frame_interval.is_some() && summary.failure.is_some())
        {
            w.write(k, &state, summary.energy_final);
        }
        w.finish()?;
    }
    if summary.accepted_steps == 0 && summary.failure.is_some() && !args.json {
        // Nothing was accepted: the failure is the whole story.
        bail!(
            "{}",
            summary
                .failure
                .as_ref()
                .map(|e| e.to_string())
                .unwrap_or_default()
        );
    }
    let stiffness = summary
        .stiffness
        .as_ref()
        .map(|found| stiffness_message(scene, &rk, found));
    let result = RunJson {
        scene: scene.name.clone(),
        method: rk.tableau.name.to_string(),
        tangent: None,
        linear_solver: None,
        threads: None,
        iterations: None,
        accelerate: None,
        dt: summary.first_dt,
        steps: summary.accepted_steps,
        t_end,
        diverged: summary.diverged(),
        diverged_step: summary
            .diverged_step
            .or(summary.failure.as_ref().map(|_| summary.accepted_steps + 1)),
        diverged_time: summary
            .diverged_time
            .or(summary.failure.as_ref().map(|_| state.t)),
        non_finite: summary.non_finite,
        failure: summary.failure.as_ref().map(|e| e.to_string()),
        passive,
        energy_scale,
        energy_initial: summary.energy_initial,
        energy_final: summary.energy_final,
        energy_max: summary.energy_max,
        energy_physical_loss: ledger.physical_loss(),
        energy_numerical_change: ledger.numerical_change(),
        newton_iterations: 0,
        rejected_steps: summary.rejected_steps as u64,
        force_evals: summary.force_evals,
        factorizations: 0,
        linear_iterations: 0,
        refactorizations: 0,
        f64_fallbacks: 0,
        seconds,
        accepted_steps: summary.accepted_steps,
        dt_min: summary.dt_min,
        dt_max: summary.dt_max,
        stiffness_detected: summary.stiffness_detected,
        stiffness,
        rtol: Some(tol.rtol()),
        atol: Some(tol.atol()),
        final_x: state.x,
        final_v: state.v,
    };
    if args.json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        print_summary(&result);
    }
    Ok(())
}
