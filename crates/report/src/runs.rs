//! One observed run of a method on a scene: energy, ledger and (optionally) every state.
use crate::ReportError;
use timestep_integrators::{
    AdaptiveError, EnergyLedger, Integrator, RunSummary, Schedule, ScheduledSummary,
    DEFAULT_MAX_STEPS,
};
use timestep_model::State;
use timestep_precision::{run_scene, RunFailure};
use timestep_scenes::Scene;

/// What a run observed, step by step (index 0 is the initial state).
#[derive(Debug, Clone)]
pub struct Trace {
    /// Method name.
    pub method: &'static str,
    /// Step (s).
    pub dt: f64,
    /// Time of each observed state (s).
    pub times: Vec<f64>,
    /// Total energy of each observed state (J).
    pub energies: Vec<f64>,
    /// Cumulative energy taken out by the damping forces (J), by the ledger.
    pub physical_loss: Vec<f64>,
    /// Cumulative energy change the damping forces do not explain (J).
    pub numerical_change: Vec<f64>,
    /// The states, when asked for.
    pub states: Vec<State>,
    /// The run's outcome.
    pub summary: RunSummary,
}

impl Trace {
    /// `(t, y)` pairs of a per-step series.
    pub fn series(&self, values: &[f64]) -> Vec<(f64, f64)> {
        self.times
            .iter()
            .copied()
            .zip(values.iter().copied())
            .collect()
    }
}

/// Run `method` on `scene` with step `dt` to `t_end`, recording the ledger (and the states
/// when `keep_states`). A diverging run is a result, not an error.
pub fn trace(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
    keep_states: bool,
) -> Result<Trace, ReportError> {
    let system = &scene.system;
    let mut ledger = EnergyLedger::for_order(system, method.order());
    let mut times = Vec::new();
    let mut energies = Vec::new();
    let mut physical_loss = Vec::new();
    let mut numerical_change = Vec::new();
    let mut states = Vec::new();
    let run = run_scene(
        scene,
        method,
        Schedule::Fixed { dt },
        t_end,
        DEFAULT_MAX_STEPS,
        &mut |_, s, _| {
            let energy = system.total_energy(s);
            ledger.observe_with(system, s, energy, None);
            times.push(s.t);
            energies.push(energy);
            physical_loss.push(ledger.physical_loss());
            numerical_change.push(ledger.numerical_change());
            if keep_states {
                states.push(s.clone());
            }
        },
    )
    .map_err(|e| match e {
        RunFailure::Setup(e) => ReportError::Integrator(e),
        RunFailure::Step(e) => ReportError::Step(e),
        RunFailure::Adaptive(AdaptiveError::Setup(e)) => ReportError::Integrator(e),
        RunFailure::Adaptive(AdaptiveError::Step(e)) => ReportError::Step(e),
    })?;
    let ScheduledSummary::Fixed(summary) = run.summary else {
        unreachable!("a fixed schedule gives a fixed-dt summary")
    };
    Ok(Trace {
        method: method.info().name,
        dt,
        times,
        energies,
        physical_loss,
        numerical_change,
        states,
        summary,
    })
}
