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
    /// Most steps the run may take (default [`DEFAULT_MAX_STEPS`]); a run that needs more is
    /// refused before its first step with [`StepError::TooManySteps`].
    pub max_steps: usize,
}

impl RunOptions {
    /// Options for a run with step `dt` (s) to `t_end` (s), at most [`DEFAULT_MAX_STEPS`] steps.
    pub fn new(dt: f64, t_end: f64, energy_scale: Option<f64>) -> Self {
        Self {
            dt,
            t_end,
            energy_scale,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

/// Factor on the energy scale above which a passive run counts as diverged.
pub const ENERGY_RISE_FACTOR: f64 = 10.0;

/// Default most steps of one run: 1e9, more than any standard scene needs at its smallest
/// sensible dt (cloth-128 at 1e-6 s for 1 s is 1e6 steps), and few enough to refuse a typo.
pub const DEFAULT_MAX_STEPS: usize = 1_000_000_000;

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

/// The steps of a run from `t_start` to `t_end` with step `dt`, checked before any work:
/// dt must be positive and finite and advance time (`t + dt != t`) at both ends, and the
/// count `ceil((t_end - t_start) / dt - 1e-9)` must not exceed `max_steps`.
pub fn planned_steps(
    t_start: f64,
    t_end: f64,
    dt: f64,
    max_steps: usize,
) -> Result<usize, StepError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::InvalidDt { dt, at_time: None });
    }
    if t_end.is_nan() || t_end <= t_start {
        return Ok(0);
    }
    // Spacing of f64 grows with |t|: if dt advances the larger end, it advances every time
    // in between. (Checked at both ends for negative start times.)
    for t in [t_start, t_end] {
        if t.is_finite() && t + dt == t {
            return Err(StepError::InvalidDt {
                dt,
                at_time: Some(t),
            });
        }
    }
    let steps = ((t_end - t_start) / dt - 1e-9).ceil().max(0.0);
    if steps.is_nan() || steps > max_steps as f64 {
        return Err(StepError::TooManySteps {
            steps,
            limit: max_steps,
            dt,
            t_start,
            t_end,
        });
    }
    Ok(steps as usize)
}

/// What `simulate` knows of an accepted state besides the state itself, handed to the
/// observer of [`simulate_observed`] so it need not recompute it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservedEnergy {
    /// Total energy (J): the bits of `System::total_energy` of the state.
    pub energy: f64,
    /// Damping power `P = F_damp . v` (W) at the state, when the next step computed it with
    /// its forces ([`StepReport::start_damping_power`](crate::StepReport)); `None` otherwise
    /// (the initial state, the last state, steppers that do not report it).
    pub damping_power: Option<f64>,
}

/// A step taken and checked for finiteness whose energy is not known yet: the energy of a
/// state comes with the next step's first force evaluation (one pass over the springs).
struct Pending {
    /// The step (1-based).
    k: usize,
    /// `diverged_time` if its energy turns out non-finite: start time plus the step taken.
    time_if_non_finite: f64,
}

/// Close step `p.k`, whose state is `s` with total energy `energy`: the summary's
/// energies and the divergence test, then `observe`. False when the energy is not finite
/// (the caller then rolls back to the state before `s`).
fn close_step(
    summary: &mut RunSummary,
    p: &Pending,
    s: &State,
    energy: f64,
    damping_power: Option<f64>,
    energy_scale: Option<f64>,
    observe: &mut dyn FnMut(usize, &State, &ObservedEnergy),
) -> bool {
    if !energy.is_finite() {
        summary.non_finite = true;
        summary.diverged_step.get_or_insert(p.k);
        summary.diverged_time.get_or_insert(p.time_if_non_finite);
        return false;
    }
    summary.steps = p.k;
    summary.energy_final = energy;
    summary.energy_max = summary.energy_max.max(energy);
    if let Some(scale) = energy_scale {
        if summary.diverged_step.is_none()
            && energy - summary.energy_initial > ENERGY_RISE_FACTOR * scale
        {
            summary.diverged_step = Some(p.k);
            summary.diverged_time = Some(s.t);
        }
    }
    let observation = ObservedEnergy {
        energy,
        damping_power,
    };
    observe(p.k, s, &observation);
    true
}

/// Run `stepper` from `state` to `options.t_end`, the last step shortened to land on it.
///
/// Refuses before the first step a dt that is not positive, finite and able to advance time
/// (`InvalidDt`) and a run longer than `options.max_steps` (`TooManySteps`). Calls
/// `observe(step, state)` for every accepted state (step 0 is the initial state), in order.
/// A run that becomes non-finite (state or energy) stops and leaves `state` at the last
/// finite state; a run that only gains energy is marked diverged at its first such step and
/// goes on to `t_end`.
///
/// The energy of step `k`'s state is taken from step `k + 1`'s report
/// ([`StepReport::start_potential_energy`](crate::StepReport)) when the stepper computes it
/// with its forces, so there is no second pass over the springs; the step is closed
/// (energy test, `observe`) one step late, with the same results as testing at once.
/// Each step is [`Stepper::step_into`] a spare buffer, so the state before it is kept for
/// the rollback without a copy; a stepper that overrides it (symplectic Euler) also sums
/// the kinetic energy and checks finiteness in its update loop, leaving `simulate` no pass
/// of its own over the particles. (`state`'s vectors may come back exchanged for others of
/// the same length.)
pub fn simulate(
    system: &System,
    stepper: &mut dyn Stepper,
    state: &mut State,
    options: &RunOptions,
    observe: &mut dyn FnMut(usize, &State),
) -> Result<RunSummary, StepError> {
    simulate_observed(system, stepper, state, options, &mut |k, s, _| {
        observe(k, s)
    })
}

/// [`simulate`], whose observer also receives what the run knows of each state
/// ([`ObservedEnergy`]: its total energy, and the damping power where the next step computed
/// it), so an observer such as the energy ledger needs no pass of its own over the forces.
/// Same steps, same summary, same bits as `simulate`.
pub fn simulate_observed(
    system: &System,
    stepper: &mut dyn Stepper,
    state: &mut State,
    options: &RunOptions,
    observe: &mut dyn FnMut(usize, &State, &ObservedEnergy),
) -> Result<RunSummary, StepError> {
    let RunOptions {
        dt,
        t_end,
        energy_scale,
        max_steps,
    } = *options;
    let planned = planned_steps(state.t, t_end, dt, max_steps)?;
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
    observe(
        0,
        state,
        &ObservedEnergy {
            energy: e0,
            damping_power: None,
        },
    );
    // `before` is the state before the current step, `older` the one before that: a step
    // whose energy, known one step late, is non-finite rolls back to `older`. The three
    // buffers rotate (swaps, no copies): each step reads `before` and writes the new state
    // into the buffer of the state three back.
    let mut before = state.clone();
    let mut older = state.clone();
    let mut pending: Option<Pending> = None;
    for k in 1..=planned {
        let h = if k == planned { t_end - state.t } else { dt };
        if h <= 0.0 {
            break;
        }
        std::mem::swap(&mut older, &mut before);
        std::mem::swap(&mut before, state);
        let time_after = before.t + h;
        let result = stepper.step_into(system, &before, state, h);
        if let Some(p) = pending.take() {
            let (potential, kinetic, power) = match &result {
                Ok(r) => (
                    r.report.start_potential_energy,
                    r.start_kinetic_energy,
                    r.report.start_damping_power,
                ),
                Err(_) => (None, None, None),
            };
            let energy = match potential {
                Some(u) => kinetic.unwrap_or_else(|| system.kinetic_energy(&before)) + u,
                None => system.total_energy(&before),
            };
            if !close_step(
                &mut summary,
                &p,
                &before,
                energy,
                power,
                energy_scale,
                observe,
            ) {
                std::mem::swap(state, &mut older);
                return Ok(summary);
            }
        }
        let end_finite = match result {
            Ok(r) => {
                summary.newton_iterations += u64::from(r.report.newton_iterations);
                summary.rejected_steps += u64::from(r.report.rejected_steps);
                r.end_finite
            }
            Err(err) => {
                std::mem::swap(state, &mut before);
                summary.diverged_step.get_or_insert(k);
                summary.diverged_time.get_or_insert(time_after);
                summary.failure = Some(err);
                return Ok(summary);
            }
        };
        if k == planned {
            state.t = t_end;
        }
        let finite = match end_finite {
            Some(values) => values && state.t.is_finite(),
            None => state.is_finite(),
        };
        if !finite {
            std::mem::swap(state, &mut before);
            summary.non_finite = true;
            summary.diverged_step.get_or_insert(k);
            summary.diverged_time.get_or_insert(time_after);
            return Ok(summary);
        }
        pending = Some(Pending {
            k,
            time_if_non_finite: time_after,
        });
    }
    if let Some(p) = pending {
        let energy = system.total_energy(state);
        if !close_step(&mut summary, &p, state, energy, None, energy_scale, observe) {
            std::mem::swap(state, &mut before);
        }
    }
    Ok(summary)
}
