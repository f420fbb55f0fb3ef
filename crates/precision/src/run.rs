//! The one way a scene is run: [`run_scene`], a method on a scene from its initial state to
//! `t_end` on either schedule, with the scene's divergence rule (the energy scale on passive
//! systems), timed as a user pays it. It lives here, the lowest crate that knows scenes and
//! methods and that every runner above depends on (the CLI's `run`, the report's traces,
//! the advice's accuracy checks, this crate's sweeps), so no crate above rebuilds the energy
//! scale or the options; a crate of its own would hold this one file.
use crate::error::{PrecisionError, RunFailure};
use std::time::Instant;
use timestep_integrators::{
    pair_names, simulate_scheduled, AdaptiveError, AdaptiveSchedule, AdaptiveSummary, EvalStats,
    ExplicitRk, Integrator, IntegratorError, Observation, ObservedEnergy, RunOptions, RunPlan,
    RunSummary, Schedule, ScheduledSummary, Stepping, Tolerances,
};
use timestep_model::State;
use timestep_scenes::Scene;

/// The energy scale of the divergence test on `scene`: its energy scale when the system is
/// passive, `None` (no energy test) otherwise.
pub fn scene_energy_scale(scene: &Scene) -> Option<f64> {
    scene.system.is_passive().then(|| scene.energy_scale())
}

/// A run of a scene: the final state, the outcome, the method's counters and timings.
#[derive(Debug, Clone)]
pub struct SceneRun {
    /// The final state (the last finite one when the run blew up).
    pub state: State,
    /// What the run reported.
    pub summary: ScheduledSummary,
    /// The stepper's counters (an error-controlled run: its force evaluations only).
    pub stats: EvalStats,
    /// The energy scale of the divergence test ([`scene_energy_scale`]).
    pub energy_scale: Option<f64>,
    /// Wall time (s) of the set-up (`init`; 0 for an error-controlled run).
    pub setup_seconds: f64,
    /// Wall time (s) of the stepping, the observer included.
    pub seconds: f64,
}

/// Run `method` on `scene` from its initial state to `t_end` on `schedule`, at most
/// `max_steps` steps (fixed dt) or step attempts (adaptive), with the divergence rule of
/// [`scene_energy_scale`]. `observe` sees every accepted state and the frames of an adaptive
/// schedule, as [`simulate_scheduled`] shows them. An adaptive schedule needs an embedded
/// pair (`NotAdaptive` otherwise). A diverging run is a result, not an error.
pub fn run_scene(
    scene: &Scene,
    method: &dyn Integrator,
    schedule: Schedule,
    t_end: f64,
    max_steps: usize,
    observe: &mut dyn FnMut(Observation, &State, Option<&ObservedEnergy>),
) -> Result<SceneRun, RunFailure> {
    let system = &scene.system;
    let energy_scale = scene_energy_scale(scene);
    let plan = RunPlan {
        max_steps,
        ..RunPlan::new(schedule, t_end, energy_scale)
    };
    let pair = method.embedded_pair();
    if let (Schedule::Adaptive(_), None) = (schedule, pair) {
        let e = IntegratorError::NotAdaptive {
            name: method.info().name.into(),
            pairs: pair_names().join(", "),
        };
        return Err(RunFailure::Adaptive(e.into()));
    }
    let setup = Instant::now();
    let mut stepper = match (schedule, pair) {
        (Schedule::Adaptive(_), Some(_)) => None,
        _ => Some(method.init(system)?),
    };
    let setup_seconds = if stepper.is_some() {
        setup.elapsed().as_secs_f64()
    } else {
        0.0
    };
    let mut state = scene.initial.clone();
    let start = Instant::now();
    let stepping = match (stepper.as_mut(), pair) {
        (Some(s), _) => Stepping::Stepper(s.as_mut()),
        (None, Some(rk)) => Stepping::Pair(rk),
        (None, None) => unreachable!("a stepper is set up for every method without a pair"),
    };
    let summary =
        simulate_scheduled(system, stepping, &mut state, &plan, observe).map_err(|e| {
            match (e, schedule) {
                (AdaptiveError::Step(e), Schedule::Fixed { .. }) => RunFailure::Step(e),
                (AdaptiveError::Setup(e), Schedule::Fixed { .. }) => RunFailure::Setup(e),
                (e, _) => RunFailure::Adaptive(e),
            }
        })?;
    let seconds = start.elapsed().as_secs_f64();
    let stats = match (&stepper, &summary) {
        (Some(s), _) => s.stats(),
        (None, ScheduledSummary::Adaptive(a)) => EvalStats {
            force_evals: a.force_evals,
            ..EvalStats::default()
        },
        (None, ScheduledSummary::Fixed(_)) => EvalStats::default(),
    };
    Ok(SceneRun {
        state,
        summary,
        stats,
        energy_scale,
        setup_seconds,
        seconds,
    })
}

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
/// (energy test on passive systems only).
pub fn run_options(scene: &Scene, dt: f64, t_end: f64) -> RunOptions {
    RunOptions::new(dt, t_end, scene_energy_scale(scene))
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
    let max_steps = timestep_integrators::DEFAULT_MAX_STEPS;
    let run = run_scene(
        scene,
        method,
        Schedule::Fixed { dt },
        t_end,
        max_steps,
        &mut |_, _, _| {},
    )
    .map_err(fail)?;
    let ScheduledSummary::Fixed(summary) = run.summary else {
        unreachable!("a fixed schedule gives a fixed-dt summary")
    };
    Ok(RunOutcome {
        state: run.state,
        summary,
        seconds: run.setup_seconds + run.seconds,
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
    let schedule = Schedule::Adaptive(AdaptiveSchedule::new(tolerances));
    let max_steps = timestep_integrators::DEFAULT_MAX_STEPS;
    let run =
        run_scene(scene, method, schedule, t_end, max_steps, &mut |_, _, _| {}).map_err(fail)?;
    let ScheduledSummary::Adaptive(summary) = run.summary else {
        unreachable!("an adaptive schedule gives an error-controlled summary")
    };
    Ok(AdaptiveOutcome {
        state: run.state,
        summary,
        seconds: run.seconds,
    })
}
