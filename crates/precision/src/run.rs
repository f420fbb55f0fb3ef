//! One run of a method on a scene from its initial state to `t_end`, timed as a user pays it.
use crate::error::{PrecisionError, RunFailure};
use std::time::Instant;
use timestep_integrators::{
    simulate, simulate_adaptive, AdaptiveOptions, AdaptiveSummary, ExplicitRk, Integrator,
    RunOptions, RunSummary, Tolerances,
};
use timestep_model::State;
use timestep_scenes::Scene;

/// The outcome of one run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The final state (the last finite one when the run blew up).
    pub state: State,
    /// What `simulate` reported; `summary.diverged()` is the divergence rule of `timestep run`.
    pub summary: RunSummary,
    /// Wall time (s) of set-up (`init`) and stepping together.
    pub seconds: f64,
}

/// The run options every work-precision run uses: the divergence rule of `timestep run`
/// (energy test on passive systems only). The one place they are built.
pub fn run_options(scene: &Scene, dt: f64, t_end: f64) -> RunOptions {
    RunOptions::new(
        dt,
        t_end,
        scene.system.is_passive().then(|| scene.energy_scale()),
    )
}

/// Run `method` on `scene` at `dt` to `t_end`, timing set-up and stepping.
pub fn run_once(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
) -> Result<RunOutcome, PrecisionError> {
    let fail = |source: RunFailure| PrecisionError::Run {
        method: method.info().name.to_string(),
        dt,
        source,
    };
    let options = run_options(scene, dt, t_end);
    let start = Instant::now();
    let mut stepper = method.init(&scene.system).map_err(|e| fail(e.into()))?;
    let mut state = scene.initial.clone();
    let summary = simulate(
        &scene.system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, _| {},
    )
    .map_err(|e| fail(e.into()))?;
    let seconds = start.elapsed().as_secs_f64();
    Ok(RunOutcome {
        state,
        summary,
        seconds,
    })
}

/// The outcome of one error-controlled run.
#[derive(Debug, Clone)]
pub struct AdaptiveOutcome {
    /// The final state.
    pub state: State,
    /// What `simulate_adaptive` reported.
    pub summary: AdaptiveSummary,
    /// Wall time (s) of set-up and stepping together.
    pub seconds: f64,
}

/// Run the embedded pair `method` on `scene` at `rtol = atol = tol` to `t_end`, timed, with
/// the divergence rule of [`run_options`].
pub fn run_adaptive_once(
    scene: &Scene,
    method: &ExplicitRk,
    tol: f64,
    t_end: f64,
) -> Result<AdaptiveOutcome, PrecisionError> {
    let fail = |source: RunFailure| PrecisionError::Run {
        method: method.tableau.name.to_string(),
        dt: tol,
        source,
    };
    let tolerances = Tolerances::new(tol, tol).map_err(|e| fail(e.into()))?;
    let options = AdaptiveOptions::new(
        tolerances,
        t_end,
        scene.system.is_passive().then(|| scene.energy_scale()),
    );
    let start = Instant::now();
    let mut state = scene.initial.clone();
    let summary = simulate_adaptive(&scene.system, method, &mut state, &options, &mut |_, _| {})
        .map_err(|e| fail(e.into()))?;
    let seconds = start.elapsed().as_secs_f64();
    Ok(AdaptiveOutcome {
        state,
        summary,
        seconds,
    })
}
