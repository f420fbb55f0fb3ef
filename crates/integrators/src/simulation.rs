use crate::{StepError, Stepper};
use timestep_model::{State, System};

/// How to run a simulation to `t_end` and when to call it diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Time step (s), > 0.
    pub dt: f64,
    /// End time (s), > start time.
    pub t_end: f64,
    /// Energy scale (J) of the divergence test on passive systems: diverged when
    /// `E - E0 > 10 * energy_scale`. `None` disables the energy test (non-passive systems).
    pub energy_scale: Option<f64>,
}

/// Factor on the energy scale above which a passive run counts as diverged.
pub const ENERGY_RISE_FACTOR: f64 = 10.0;

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: usize,
    /// Steps planned: `ceil(t_end / dt - 1e-9)`.
    pub planned_steps: usize,
    /// First step (1-based) at which the run met a divergence condition.
    pub diverged_step: Option<usize>,
    /// Time at the end of that step (s).
    pub diverged_time: Option<f64>,
    /// True when the state became non-finite (the run stopped; the state is the last finite one).
    pub non_finite: bool,
    /// Total energy at the start (J).
    pub energy_initial: f64,
    /// Total energy at the end (J), of the last finite state.
    pub energy_final: f64,
    /// Largest total energy seen (J), over finite states.
    pub energy_max: f64,
    /// Newton iterations over the run.
    pub newton_iterations: u64,
    /// Half-step retries over the run.
    pub rejected_steps: u64,
    /// An implicit step that failed for good (the run stopped there).
    pub failure: Option<StepError>,
}

impl RunSummary {
    /// True when the run met a divergence condition or a step failed for good.
    pub fn diverged(&self) -> bool {
        self.diverged_step.is_some()
    }
}

/// Number of steps to reach `duration` with step `dt`: `ceil(duration / dt - 1e-9)`.
pub fn step_count(duration: f64, dt: f64) -> usize {
    (duration / dt - 1e-9).ceil().max(0.0) as usize
}

/// Run `stepper` from `state` to `options.t_end`, the last step shortened to land on it.
///
/// Calls `observe(step, state)` after every step (step 0 is the initial state). A run that
/// becomes non-finite stops and leaves `state` at the last finite state; a run that only
/// gains energy is marked diverged at its first such step and goes on to `t_end`.
pub fn simulate(
    system: &System,
    stepper: &mut dyn Stepper,
    state: &mut State,
    options: &RunOptions,
    observe: &mut dyn FnMut(usize, &State),
) -> Result<RunSummary, StepError> {
    let RunOptions {
        dt,
        t_end,
        energy_scale,
    } = *options;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::InvalidDt { dt });
    }
    let planned = step_count(t_end - state.t, dt);
    let e0 = system.total_energy(state);
    let mut summary = RunSummary {
        steps: 0,
        planned_steps: planned,
        diverged_step: None,
        diverged_time: None,
        non_finite: false,
        energy_initial: e0,
        energy_final: e0,
        energy_max: e0,
        newton_iterations: 0,
        rejected_steps: 0,
        failure: None,
    };
    observe(0, state);
    let mut last_good = state.clone();
    for k in 1..=planned {
        let h = if k == planned { t_end - state.t } else { dt };
        if h <= 0.0 {
            break;
        }
        last_good.clone_from(state);
        match stepper.step(system, state, h) {
            Ok(report) => {
                summary.newton_iterations += u64::from(report.newton_iterations);
                summary.rejected_steps += u64::from(report.rejected_steps);
            }
            Err(err) => {
                state.clone_from(&last_good);
                summary.diverged_step.get_or_insert(k);
                summary.diverged_time.get_or_insert(last_good.t + h);
                summary.failure = Some(err);
                break;
            }
        }
        if k == planned {
            state.t = t_end;
        }
        let energy = system.total_energy(state);
        if !state.is_finite() || !energy.is_finite() {
            state.clone_from(&last_good);
            summary.non_finite = true;
            summary.diverged_step.get_or_insert(k);
            summary.diverged_time.get_or_insert(last_good.t + h);
            break;
        }
        summary.steps = k;
        summary.energy_final = energy;
        summary.energy_max = summary.energy_max.max(energy);
        if let Some(scale) = energy_scale {
            if summary.diverged_step.is_none() && energy - e0 > ENERGY_RISE_FACTOR * scale {
                summary.diverged_step = Some(k);
                summary.diverged_time = Some(state.t);
            }
        }
        observe(k, state);
    }
    Ok(summary)
}
