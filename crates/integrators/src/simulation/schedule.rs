//! The schedule of a run and the one entry that runs either schedule: a fixed dt is a
//! controller that always accepts; an embedded pair's steps are accepted by its error estimate.
use super::bounds::DEFAULT_MAX_STEPS;
use super::fixed::{simulate_observed, ObservedEnergy, RunOptions, RunSummary};
use crate::adaptive::{
    simulate_adaptive, AdaptiveOptions, AdaptiveSummary, Observation, PiController, Tolerances,
    DEFAULT_DT_FLOOR, DEFAULT_MAX_REJECTIONS,
};
use crate::{AdaptiveError, ExplicitRk, Integrator, StepError, Stepper};
use timestep_model::{State, System};

/// How the steps of a run are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Schedule {
    /// Every step `dt` (s), the last one shortened to land on `t_end`.
    Fixed {
        /// Time step (s), > 0.
        dt: f64,
    },
    /// Error-controlled steps of an embedded pair.
    Adaptive(AdaptiveSchedule),
}

/// The error control of an adaptive schedule (the fields of [`AdaptiveOptions`] that are
/// not the run's end, divergence test or work bound).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSchedule {
    /// Error tolerances.
    pub tolerances: Tolerances,
    /// First step to try (s); `None`: the starting-step heuristic.
    pub initial_dt: Option<f64>,
    /// Largest step (s); `None`: the whole run.
    pub dt_max: Option<f64>,
    /// Smallest step (s) before the run stops (default [`DEFAULT_DT_FLOOR`]).
    pub dt_floor: f64,
    /// Most rejections of one step in a row (default [`DEFAULT_MAX_REJECTIONS`]).
    pub max_rejections: usize,
    /// Frames every this many seconds by dense output; `None`: accepted steps only.
    pub frame_interval: Option<f64>,
    /// The step-size controller; `None`: [`PiController::for_method`].
    pub controller: Option<PiController>,
}

impl AdaptiveSchedule {
    /// Error control at `tolerances`, every other field at its default.
    pub fn new(tolerances: Tolerances) -> Self {
        Self {
            tolerances,
            initial_dt: None,
            dt_max: None,
            dt_floor: DEFAULT_DT_FLOOR,
            max_rejections: DEFAULT_MAX_REJECTIONS,
            frame_interval: None,
            controller: None,
        }
    }
}

/// A run: its schedule, its end, its divergence test and its work bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPlan {
    /// How the steps are chosen.
    pub schedule: Schedule,
    /// End time (s).
    pub t_end: f64,
    /// Energy scale (J) of the divergence test; `None` disables it (non-passive systems).
    pub energy_scale: Option<f64>,
    /// Most steps (fixed dt) or step attempts (adaptive) the run may take.
    pub max_steps: usize,
}

impl RunPlan {
    /// A plan to `t_end` with at most [`DEFAULT_MAX_STEPS`] steps.
    pub fn new(schedule: Schedule, t_end: f64, energy_scale: Option<f64>) -> Self {
        Self {
            schedule,
            t_end,
            energy_scale,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }

    /// The options of [`simulate`](crate::simulate) for the fixed step `dt`.
    pub fn fixed_options(&self, dt: f64) -> RunOptions {
        RunOptions {
            max_steps: self.max_steps,
            ..RunOptions::new(dt, self.t_end, self.energy_scale)
        }
    }

    /// The options of [`simulate_adaptive`] for the error control `a`.
    pub fn adaptive_options(&self, a: &AdaptiveSchedule) -> AdaptiveOptions {
        AdaptiveOptions {
            tolerances: a.tolerances,
            t_end: self.t_end,
            initial_dt: a.initial_dt,
            dt_max: a.dt_max,
            dt_floor: a.dt_floor,
            max_rejections: a.max_rejections,
            max_steps: self.max_steps,
            energy_scale: self.energy_scale,
            frame_interval: a.frame_interval,
            controller: a.controller,
        }
    }
}

/// What steps a run: a stepper set up for the system (fixed dt), or an embedded pair (its
/// error-controlled steps, or, at a fixed dt, its own stepper).
pub enum Stepping<'a> {
    /// A stepper from [`Integrator::init`].
    Stepper(&'a mut dyn Stepper),
    /// An embedded pair.
    Pair(&'a ExplicitRk),
}

/// The outcome of a run of either schedule.
#[derive(Debug, Clone, PartialEq)]
pub enum ScheduledSummary {
    /// A fixed-dt run.
    Fixed(RunSummary),
    /// An error-controlled run.
    Adaptive(AdaptiveSummary),
}

impl ScheduledSummary {
    /// True when the run met a divergence condition or stopped on a failure.
    pub fn diverged(&self) -> bool {
        match self {
            Self::Fixed(s) => s.diverged(),
            Self::Adaptive(s) => s.diverged(),
        }
    }

    /// Accepted steps.
    pub fn steps(&self) -> usize {
        match self {
            Self::Fixed(s) => s.steps,
            Self::Adaptive(s) => s.accepted_steps,
        }
    }

    /// Total energy at the end (J), of the last finite state.
    pub fn energy_final(&self) -> f64 {
        match self {
            Self::Fixed(s) => s.energy_final,
            Self::Adaptive(s) => s.energy_final,
        }
    }

    /// Why the run stopped before `t_end`, if a step failed for good.
    pub fn failure(&self) -> Option<&StepError> {
        match self {
            Self::Fixed(s) => s.failure.as_ref(),
            Self::Adaptive(s) => s.failure.as_ref(),
        }
    }
}

/// Run `stepping` from `state` as `plan` says; `observe` sees every accepted state
/// ([`Observation::Step`], with what the run knows of its energy at a fixed dt) and the
/// frames of an adaptive schedule ([`Observation::Frame`], no energy). The fixed schedule is
/// [`simulate_observed`], the adaptive one [`simulate_adaptive`]: same steps, same bits.
/// A stepper cannot run an adaptive schedule (`NotAdaptive`); a pair at a fixed dt is set up
/// as a stepper first.
pub fn simulate_scheduled(
    system: &System,
    stepping: Stepping<'_>,
    state: &mut State,
    plan: &RunPlan,
    observe: &mut dyn FnMut(Observation, &State, Option<&ObservedEnergy>),
) -> Result<ScheduledSummary, AdaptiveError> {
    match (plan.schedule, stepping) {
        (Schedule::Fixed { dt }, Stepping::Stepper(stepper)) => {
            fixed(system, stepper, state, &plan.fixed_options(dt), observe)
        }
        (Schedule::Fixed { dt }, Stepping::Pair(rk)) => {
            let mut stepper = rk.init(system)?;
            fixed(
                system,
                stepper.as_mut(),
                state,
                &plan.fixed_options(dt),
                observe,
            )
        }
        (Schedule::Adaptive(a), Stepping::Pair(rk)) => {
            let options = plan.adaptive_options(&a);
            let summary =
                simulate_adaptive(system, rk, state, &options, &mut |o, s| observe(o, s, None))?;
            Ok(ScheduledSummary::Adaptive(summary))
        }
        (Schedule::Adaptive(_), Stepping::Stepper(_)) => Err(crate::IntegratorError::NotAdaptive {
            name: "this stepper".into(),
            pairs: crate::pair_names().join(", "),
        }
        .into()),
    }
}

/// The fixed schedule through [`simulate_observed`].
fn fixed(
    system: &System,
    stepper: &mut dyn Stepper,
    state: &mut State,
    options: &RunOptions,
    observe: &mut dyn FnMut(Observation, &State, Option<&ObservedEnergy>),
) -> Result<ScheduledSummary, AdaptiveError> {
    let summary = simulate_observed(system, stepper, state, options, &mut |k, s, seen| {
        observe(Observation::Step(k), s, Some(seen))
    })?;
    Ok(ScheduledSummary::Fixed(summary))
}
