//! One observed run of a method on a scene: energy, ledger and (optionally) every state.
use crate::ReportError;
use timestep_integrators::{simulate, EnergyLedger, Integrator, RunOptions, RunSummary};
use timestep_model::State;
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
    let mut stepper = method.init(system)?;
    let mut state = scene.initial.clone();
    let mut ledger = EnergyLedger::for_order(system, method.order());
    let options = RunOptions::new(dt, t_end, system.is_passive().then(|| scene.energy_scale()));
    let mut t = Trace {
        method: method.info().name,
        dt,
        times: Vec::new(),
        energies: Vec::new(),
        physical_loss: Vec::new(),
        numerical_change: Vec::new(),
        states: Vec::new(),
        summary: RunSummary {
            steps: 0,
            planned_steps: 0,
            diverged_step: None,
            diverged_time: None,
            non_finite: false,
            energy_initial: 0.0,
            energy_final: 0.0,
            energy_max: 0.0,
            newton_iterations: 0,
            rejected_steps: 0,
            failure: None,
        },
    };
    let summary = simulate(
        system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, s| {
            ledger.observe(system, s);
            t.times.push(s.t);
            t.energies.push(system.total_energy(s));
            t.physical_loss.push(ledger.physical_loss());
            t.numerical_change.push(ledger.numerical_change());
            if keep_states {
                t.states.push(s.clone());
            }
        },
    )?;
    t.summary = summary;
    Ok(t)
}
