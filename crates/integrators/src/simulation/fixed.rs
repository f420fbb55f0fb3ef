//! The fixed-dt schedule: a controller of the stepping loop that proposes `dt` and accepts
//! every step, the last one shortened to land on `t_end`.
use super::bounds::{planned_steps, DEFAULT_MAX_STEPS};
use super::divergence::{is_diverged, DivergenceWatch};
use super::stepping_loop::{step_loop, Controller, Tried};
use crate::{StepError, StepIntoReport, Stepper};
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
        is_diverged(self.diverged_step, self.failure.as_ref())
    }

    /// A summary of no steps yet, `planned_steps` planned.
    fn planned(planned_steps: usize) -> Self {
        Self {
            steps: 0,
            planned_steps,
            diverged_step: None,
            diverged_time: None,
            non_finite: false,
            energy_initial: 0.0,
            energy_final: 0.0,
            energy_max: 0.0,
            newton_iterations: 0,
            rejected_steps: 0,
            failure: None,
        }
    }

    /// The watch's energies and divergence, taken into the summary.
    fn with_watch(self, watch: &DivergenceWatch) -> Self {
        Self {
            diverged_step: watch.diverged_step,
            diverged_time: watch.diverged_time,
            non_finite: watch.non_finite,
            energy_initial: watch.energy_initial,
            energy_final: watch.energy_final,
            energy_max: watch.energy_max,
            ..self
        }
    }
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
    let planned = planned_steps(state.t, options.t_end, options.dt, options.max_steps)?;
    let e0 = system.total_energy(state);
    let initial = ObservedEnergy {
        energy: e0,
        damping_power: None,
    };
    observe(0, state, &initial);
    let mut run = FixedRun {
        system,
        options,
        planned,
        watch: DivergenceWatch::new(e0, options.energy_scale),
        summary: RunSummary::planned(planned),
        observe,
        stepper,
        before: state.clone(),
        older: state.clone(),
        state,
        pending: None,
        k: 0,
    };
    let t0 = run.state.t;
    step_loop(&mut run, t0);
    let FixedRun { summary, watch, .. } = run;
    Ok(summary.with_watch(&watch))
}

/// A step taken and checked for finiteness whose energy is not known yet: the energy of a
/// state comes with the next step's first force evaluation (one pass over the springs).
struct Pending {
    /// The step (1-based).
    k: usize,
    /// `diverged_time` if its energy turns out non-finite: start time plus the step taken.
    time_if_non_finite: f64,
}

/// One fixed-dt run in progress: the controller that always accepts. `before` is the state
/// before the current step, `older` the one before that: a step whose energy, known one step
/// late, is non-finite rolls back to `older`. The three buffers rotate (swaps, no copies):
/// each step reads `before` and writes the new state into the buffer of the state three back.
struct FixedRun<'a, 'o> {
    system: &'a System,
    options: &'a RunOptions,
    planned: usize,
    watch: DivergenceWatch,
    summary: RunSummary,
    observe: &'o mut dyn FnMut(usize, &State, &ObservedEnergy),
    stepper: &'o mut dyn Stepper,
    state: &'o mut State,
    before: State,
    older: State,
    pending: Option<Pending>,
    /// The step being taken (1-based).
    k: usize,
}

impl Controller for FixedRun<'_, '_> {
    fn propose(&mut self, _t: f64) -> Option<(f64, bool)> {
        if self.k == self.planned {
            return None;
        }
        self.k += 1;
        let last = self.k == self.planned;
        let h = if last {
            self.options.t_end - self.state.t
        } else {
            self.options.dt
        };
        (h > 0.0).then_some((h, last))
    }

    /// The planned steps were checked against `max_steps` before the first.
    fn bound(&mut self, _t: f64, _h: f64) -> Result<(), StepError> {
        Ok(())
    }

    fn fail(&mut self, failure: StepError) {
        self.summary.failure = Some(failure);
    }

    fn try_step(&mut self, _t: f64, h: f64, last: bool) -> Tried {
        let k = self.k;
        std::mem::swap(&mut self.older, &mut self.before);
        std::mem::swap(&mut self.before, self.state);
        let time_after = self.before.t + h;
        let result = self
            .stepper
            .step_into(self.system, &self.before, self.state, h);
        if let Some(p) = self.pending.take() {
            let energy = energy_before(self.system, &result, &self.before);
            let power = result
                .as_ref()
                .ok()
                .and_then(|r| r.report.start_damping_power);
            if !self.close_step(&p, false, energy, power) {
                std::mem::swap(self.state, &mut self.older);
                return Tried::Stopped;
            }
        }
        let end_finite = match result {
            Ok(r) => {
                self.summary.newton_iterations += u64::from(r.report.newton_iterations);
                self.summary.rejected_steps += u64::from(r.report.rejected_steps);
                r.end_finite
            }
            Err(err) => {
                std::mem::swap(self.state, &mut self.before);
                self.watch.stop_failed(k, time_after);
                self.summary.failure = Some(err);
                return Tried::Stopped;
            }
        };
        if last {
            self.state.t = self.options.t_end;
        }
        let finite = match end_finite {
            Some(values) => values && self.state.t.is_finite(),
            None => self.state.is_finite(),
        };
        if !finite {
            std::mem::swap(self.state, &mut self.before);
            self.watch.stop_non_finite(k, time_after);
            return Tried::Stopped;
        }
        self.pending = Some(Pending {
            k,
            time_if_non_finite: time_after,
        });
        Tried::Accepted {
            t_new: self.state.t,
        }
    }

    /// The last step's energy, which no next step computes.
    fn finish(&mut self, _t: f64) {
        if let Some(p) = self.pending.take() {
            let energy = self.system.total_energy(self.state);
            if !self.close_step(&p, true, energy, None) {
                std::mem::swap(self.state, &mut self.before);
            }
        }
    }
}

/// The energy of `before`, the state the step of `result` started from: its kinetic and
/// potential parts from the step's report when the step computed them (the kinetic energy in
/// its update loop, the potential energy with its forces).
fn energy_before(
    system: &System,
    result: &Result<StepIntoReport, StepError>,
    before: &State,
) -> f64 {
    let (potential, kinetic) = match result {
        Ok(r) => (r.report.start_potential_energy, r.start_kinetic_energy),
        Err(_) => (None, None),
    };
    // `System::total_energy`'s sum: kinetic + potential, each from the report when it has it.
    let kinetic = kinetic.unwrap_or_else(|| system.kinetic_energy(before));
    kinetic + potential.unwrap_or_else(|| system.potential_energy(before))
}

impl FixedRun<'_, '_> {
    /// Close step `p.k`, whose state is `before` (or, `at_end`, the current state) with total
    /// energy `energy`: the watch, then `observe`. False when the energy is not finite (the
    /// caller then rolls back to the state before it).
    fn close_step(
        &mut self,
        p: &Pending,
        at_end: bool,
        energy: f64,
        damping_power: Option<f64>,
    ) -> bool {
        if !energy.is_finite() {
            self.watch.stop_non_finite(p.k, p.time_if_non_finite);
            return false;
        }
        let s: &State = if at_end { self.state } else { &self.before };
        self.summary.steps = p.k;
        self.watch.record(p.k, s.t, energy);
        let observation = ObservedEnergy {
            energy,
            damping_power,
        };
        (self.observe)(p.k, s, &observation);
        true
    }
}
