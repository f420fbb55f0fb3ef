//! The divergence watch both schedules share: one energy test, one non-finite rule, one
//! meaning of "diverged".
use crate::StepError;

/// Factor on the energy scale above which a passive run counts as diverged.
pub const ENERGY_RISE_FACTOR: f64 = 10.0;

/// Watches the accepted states of a run: the energies seen and the first step that met a
/// divergence condition (energy rise, non-finite state, a step that failed for good).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceWatch {
    /// Energy scale (J) of the test: diverged when `E - E0 > 10 * energy_scale`; `None`
    /// disables it (non-passive systems).
    pub energy_scale: Option<f64>,
    /// Total energy at the start (J).
    pub energy_initial: f64,
    /// Total energy of the last recorded state (J).
    pub energy_final: f64,
    /// Largest total energy recorded (J).
    pub energy_max: f64,
    /// First step (1-based) that met a divergence condition.
    pub diverged_step: Option<usize>,
    /// Time at the end of that step (s).
    pub diverged_time: Option<f64>,
    /// True when a state became non-finite (the run stopped at the last finite state).
    pub non_finite: bool,
}

impl DivergenceWatch {
    /// A watch for a run starting at total energy `energy_initial` (J).
    pub fn new(energy_initial: f64, energy_scale: Option<f64>) -> Self {
        Self {
            energy_scale,
            energy_initial,
            energy_final: energy_initial,
            energy_max: energy_initial,
            diverged_step: None,
            diverged_time: None,
            non_finite: false,
        }
    }

    /// Record accepted step `k`'s state at time `t` with finite total `energy`: the energies
    /// and the energy-rise test (the run goes on after a rise).
    pub fn record(&mut self, k: usize, t: f64, energy: f64) {
        self.energy_final = energy;
        self.energy_max = self.energy_max.max(energy);
        if let Some(scale) = self.energy_scale {
            if self.diverged_step.is_none()
                && energy - self.energy_initial > ENERGY_RISE_FACTOR * scale
            {
                self.diverged_step = Some(k);
                self.diverged_time = Some(t);
            }
        }
    }

    /// Step `k`, ending at `t`, left a non-finite state (the run stops).
    pub fn stop_non_finite(&mut self, k: usize, t: f64) {
        self.non_finite = true;
        self.stop_failed(k, t);
    }

    /// Step `k`, ending at `t`, failed for good (the run stops).
    pub fn stop_failed(&mut self, k: usize, t: f64) {
        self.diverged_step.get_or_insert(k);
        self.diverged_time.get_or_insert(t);
    }
}

/// The one definition of a diverged run: it met a divergence condition, or stopped on a
/// failure.
pub(crate) fn is_diverged(diverged_step: Option<usize>, failure: Option<&StepError>) -> bool {
    diverged_step.is_some() || failure.is_some()
}
