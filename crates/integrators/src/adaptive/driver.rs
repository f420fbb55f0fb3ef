//! The error-controlled schedule: trial steps accepted by their error estimate, frames by
//! dense output, the stiffness test.
use super::{FrameClock, PiController, StiffnessDetector, StiffnessReport, Tolerances};
use crate::error::AdaptiveError;
use crate::simulation::{is_diverged, step_loop, Controller, DivergenceWatch, StepBudget, Tried};
use crate::{
    pair_names, ExplicitRk, IntegratorError, ParticleOde, RkCache, StepError, DEFAULT_MAX_STEPS,
};
use timestep_model::{State, System};

/// Default floor on an error-controlled step (s): far below any step a standard scene needs
/// (cloth-64 at rtol 1e-8 steps around 1e-5 s), so reaching it means the estimate cannot be met.
pub const DEFAULT_DT_FLOOR: f64 = 1e-12;

/// Default most rejections of one step in a row: with the cut of at least 5x per rejection
/// the step shrinks by `5^-32 ~ 4e-23` first, so the floor normally ends the run sooner.
pub const DEFAULT_MAX_REJECTIONS: usize = 32;

/// How to run an embedded pair to `t_end` under error control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    /// Error tolerances.
    pub tolerances: Tolerances,
    /// End time (s), > start time.
    pub t_end: f64,
    /// First step to try (s); `None`: Hairer's starting-step heuristic ([`ExplicitRk::initial_step`]).
    pub initial_dt: Option<f64>,
    /// Largest step (s); `None`: the whole run.
    pub dt_max: Option<f64>,
    /// Smallest step (s) before the run stops with [`StepError::StepSizeTooSmall`]; the floor
    /// is at least 16 ulp of the current time. Default [`DEFAULT_DT_FLOOR`].
    pub dt_floor: f64,
    /// Most rejections of one step in a row ([`StepError::TooManyRejections`]).
    pub max_rejections: usize,
    /// Most step attempts, accepted and rejected ([`StepError::StepBudgetExhausted`]).
    pub max_steps: usize,
    /// Energy scale (J) of the divergence test, as in [`RunOptions`](crate::RunOptions).
    pub energy_scale: Option<f64>,
    /// Observe frames every this many seconds from the start, by dense output (and the end
    /// state at `t_end`); `None`: no frames, only accepted steps.
    pub frame_interval: Option<f64>,
    /// The step-size controller; `None`: [`PiController::for_method`].
    pub controller: Option<PiController>,
}

impl AdaptiveOptions {
    /// Options with the defaults for everything but the tolerances, `t_end` and energy scale.
    pub fn new(tolerances: Tolerances, t_end: f64, energy_scale: Option<f64>) -> Self {
        Self {
            tolerances,
            t_end,
            initial_dt: None,
            dt_max: None,
            dt_floor: DEFAULT_DT_FLOOR,
            max_rejections: DEFAULT_MAX_REJECTIONS,
            max_steps: DEFAULT_MAX_STEPS,
            energy_scale,
            frame_interval: None,
            controller: None,
        }
    }
}

/// What [`simulate_adaptive`] shows the observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observation {
    /// The state after accepted step `k` (0: the initial state).
    Step(usize),
    /// Frame `j` at `t0 + j * frame_interval` by dense output (0: the initial state), or,
    /// last, the end state at `t_end` when that is not on the frame grid.
    Frame(usize),
}

/// The outcome of an error-controlled run.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveSummary {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected (and retried) steps.
    pub rejected_steps: usize,
    /// Smallest accepted step (s), leaving out a last step shortened to land on `t_end`
    /// (unless it is the only one).
    pub dt_min: f64,
    /// Largest accepted step (s).
    pub dt_max: f64,
    /// The first step tried (s): `initial_dt`, or the starting-step heuristic's choice.
    pub first_dt: f64,
    /// True when the stiffness test fired.
    pub stiffness_detected: bool,
    /// What the stiffness test found, when it fired.
    pub stiffness: Option<StiffnessReport>,
    /// Frames observed (with `frame_interval`), the initial one included.
    pub frames: usize,
    /// Right-hand-side evaluations.
    pub force_evals: u64,
    /// First accepted step (1-based) at which the run met a divergence condition.
    pub diverged_step: Option<usize>,
    /// Time at the end of that step (s).
    pub diverged_time: Option<f64>,
    /// True when the energy became non-finite (the run stopped at the last finite state).
    pub non_finite: bool,
    /// Total energy at the start (J).
    pub energy_initial: f64,
    /// Total energy at the end (J).
    pub energy_final: f64,
    /// Largest total energy seen at accepted steps (J).
    pub energy_max: f64,
    /// Why the run stopped before `t_end`, if it did.
    pub failure: Option<StepError>,
}

impl AdaptiveSummary {
    /// True when the run met a divergence condition or stopped on a failure.
    pub fn diverged(&self) -> bool {
        is_diverged(self.diverged_step, self.failure.as_ref())
    }
}

/// Run the embedded pair `method` from `state` to `options.t_end` under error control.
///
/// Each trial step is accepted when its error norm ([`ExplicitRk::error_norm`]) is at most 1
/// and retried with a smaller step otherwise, the step sizes chosen by the PI controller; the
/// last step lands on `t_end`. The divergence rule is [`simulate`](crate::simulate)'s: an
/// accepted state whose energy rose by more than `10 * energy_scale` marks the run diverged
/// (it goes on), a non-finite energy stops it at the last finite state. A step below the
/// floor, too many rejections in a row or too many attempts stop the run with the
/// [`StepError`] in [`AdaptiveSummary::failure`]. `observe` sees every accepted state
/// ([`Observation::Step`]) and, with `frame_interval`, the frames at their exact times by
/// dense output ([`Observation::Frame`]) without shortening any step. Allocation-free after
/// its set-up. Refused before the first step: a method without an error estimate, a frame
/// interval or initial step that is not positive and finite, a state of the wrong length.
pub fn simulate_adaptive(
    system: &System,
    method: &ExplicitRk,
    state: &mut State,
    options: &AdaptiveOptions,
    observe: &mut dyn FnMut(Observation, &State),
) -> Result<AdaptiveSummary, AdaptiveError> {
    let fsal = check_adaptive(system, method, state, options)?;
    let t0 = state.t;
    let mut run = PairRun::new(system, method, state, options, fsal, observe);
    (run.observe)(Observation::Step(0), run.state);
    if run.clock.is_some() {
        (run.observe)(Observation::Frame(0), run.state);
        run.summary.frames = 1;
    }
    if options.t_end.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
        return Ok(run.summary.with_watch(&run.watch));
    }
    run.start();
    step_loop(&mut run, t0);
    Ok(run.summary.with_watch(&run.watch))
}

/// Refuse before the first step what does not fit: a method without an error estimate,
/// an initial step or a state that does not fit, a frame interval that is not positive and
/// finite, frames from a pair without dense output. Returns whether the pair is FSAL.
fn check_adaptive(
    system: &System,
    method: &ExplicitRk,
    state: &State,
    options: &AdaptiveOptions,
) -> Result<bool, AdaptiveError> {
    let Some(pair) = &method.tableau.embedded else {
        return Err(IntegratorError::NotAdaptive {
            name: method.tableau.name.into(),
            pairs: pair_names().join(", "),
        }
        .into());
    };
    crate::method::check_step(system, state, options.initial_dt.unwrap_or(1.0))?;
    if let Some(every) = options.frame_interval {
        if !(every.is_finite() && every > 0.0) {
            return Err(StepError::InvalidDt {
                dt: every,
                at_time: None,
            }
            .into());
        }
    }
    if options.frame_interval.is_some() && pair.dense.is_none() {
        return Err(IntegratorError::BadTableau {
            name: method.tableau.name.into(),
            problem: "no dense output for frames".into(),
        }
        .into());
    }
    Ok(pair.fsal)
}

impl AdaptiveSummary {
    /// A summary of no steps yet.
    fn empty() -> Self {
        Self {
            accepted_steps: 0,
            rejected_steps: 0,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            first_dt: 0.0,
            stiffness_detected: false,
            stiffness: None,
            frames: 0,
            force_evals: 0,
            diverged_step: None,
            diverged_time: None,
            non_finite: false,
            energy_initial: 0.0,
            energy_final: 0.0,
            energy_max: 0.0,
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

/// One error-controlled run in progress: the pair's buffers, the step-size controller, the
/// watch and the observer. `y0` holds the current state (`state`) as one vector, `y1` the
/// trial step's; `h` is the next step to try.
struct PairRun<'a, 'o> {
    system: &'a System,
    method: &'a ExplicitRk,
    options: &'a AdaptiveOptions,
    ode: ParticleOde<'a>,
    fsal: bool,
    cache: RkCache,
    y0: Vec<f64>,
    y1: Vec<f64>,
    dense: Vec<f64>,
    trial: State,
    frame: State,
    controller: PiController,
    detector: Option<StiffnessDetector>,
    clock: Option<FrameClock>,
    watch: DivergenceWatch,
    budget: StepBudget,
    summary: AdaptiveSummary,
    last_short: Option<f64>,
    last_frame_t: f64,
    observe: &'o mut dyn FnMut(Observation, &State),
    state: &'o mut State,
    h: f64,
    h_max: f64,
    first_known: bool,
    in_a_row: usize,
}

impl<'a, 'o> PairRun<'a, 'o> {
    /// Allocate every buffer of the run from `state` (nothing is allocated after this).
    fn new(
        system: &'a System,
        method: &'a ExplicitRk,
        state: &'o mut State,
        options: &'a AdaptiveOptions,
        fsal: bool,
        observe: &'o mut dyn FnMut(Observation, &State),
    ) -> Self {
        let n = system.dof();
        let dim = 2 * n;
        let frames_wanted = options.frame_interval.is_some();
        let mut y0 = vec![0.0; dim];
        y0[..n].copy_from_slice(&state.x);
        y0[n..].copy_from_slice(&state.v);
        let stiffness = method.tableau.embedded.as_ref().and_then(|p| p.stiffness);
        Self {
            system,
            method,
            options,
            ode: ParticleOde { system },
            fsal,
            cache: method.cache(dim),
            y0,
            y1: vec![0.0; dim],
            dense: vec![0.0; if frames_wanted { dim } else { 0 }],
            trial: state.clone(),
            frame: state.clone(),
            controller: options
                .controller
                .unwrap_or_else(|| PiController::for_method(method)),
            detector: stiffness.map(|s| StiffnessDetector::new(s.limit)),
            clock: options
                .frame_interval
                .map(|every| FrameClock::new(state.t, every)),
            watch: DivergenceWatch::new(system.total_energy(state), options.energy_scale),
            budget: StepBudget {
                max_steps: options.max_steps,
                attempts: 0,
            },
            summary: AdaptiveSummary::empty(),
            last_short: None,
            last_frame_t: state.t,
            observe,
            h: 0.0,
            h_max: options
                .dt_max
                .unwrap_or(f64::INFINITY)
                .min(options.t_end - state.t),
            first_known: false,
            in_a_row: 0,
            state,
        }
    }

    /// The first step: `initial_dt`, or the starting-step heuristic's choice.
    fn start(&mut self) {
        let t0 = self.state.t;
        let tol = self.options.tolerances;
        self.h = match self.options.initial_dt {
            Some(dt) => dt.min(self.h_max),
            None => self.method.initial_step(
                &mut self.cache,
                &self.ode,
                t0,
                &self.y0,
                tol.rtol(),
                tol.atol(),
                self.h_max,
            ),
        };
        self.summary.first_dt = self.h;
        // `initial_step` leaves f(t0, y0) as the first stage.
        self.first_known = self.options.initial_dt.is_none();
    }

    /// Accept the trial step from `t` to `t_new` (step `h`, `last` when it lands on `t_end`):
    /// the watch, the stiffness test, the frames it passes, then `state` becomes the trial's.
    /// False when the trial's energy is not finite (the run stops at `state`).
    fn accept(
        &mut self,
        t: f64,
        t_new: f64,
        h: f64,
        last: bool,
        end_potential: Option<f64>,
    ) -> bool {
        let n = self.system.dof();
        self.trial.x.copy_from_slice(&self.y1[..n]);
        self.trial.v.copy_from_slice(&self.y1[n..]);
        self.trial.t = t_new;
        let energy = match end_potential {
            Some(u) => self.system.kinetic_energy(&self.trial) + u,
            None => self.system.total_energy(&self.trial),
        };
        if !energy.is_finite() {
            self.watch
                .stop_non_finite(self.summary.accepted_steps + 1, t_new);
            return false;
        }
        self.summary.accepted_steps += 1;
        let k = self.summary.accepted_steps;
        if last && k > 1 {
            self.last_short = Some(h);
        } else {
            self.summary.dt_min = self.summary.dt_min.min(h);
        }
        self.summary.dt_max = self.summary.dt_max.max(h);
        self.watch.record(k, t_new, energy);
        if let Some(d) = self.detector.as_mut() {
            if let Some(hl) = self.method.stiffness_estimate(&self.cache, &self.y1, h) {
                if let Some(found) = d.observe(hl, t_new, h) {
                    self.summary.stiffness_detected = true;
                    self.summary.stiffness = Some(found);
                }
            }
        }
        self.frames(t, t_new, h);
        std::mem::swap(self.state, &mut self.trial);
        std::mem::swap(&mut self.y0, &mut self.y1);
        self.method.reuse_last_stage(&mut self.cache);
        (self.observe)(Observation::Step(k), self.state);
        true
    }

    /// Observe the frames due in the accepted step from `t` to `t_new` (the trial state),
    /// between its ends by dense output.
    fn frames(&mut self, t: f64, t_new: f64, h: f64) {
        let n = self.system.dof();
        let Some(c) = self.clock.as_mut() else {
            return;
        };
        while c.due_by(t_new) {
            let tf = c.next_time();
            if tf >= t_new {
                // On the step's end: the step's own state, no interpolation error.
                self.frame.clone_from(&self.trial);
            } else {
                let theta = ((tf - t) / h).clamp(0.0, 1.0);
                self.method
                    .dense_output(&self.cache, &self.y0, h, theta, &mut self.dense);
                self.frame.x.copy_from_slice(&self.dense[..n]);
                self.frame.v.copy_from_slice(&self.dense[n..]);
            }
            self.frame.t = tf.min(t_new);
            self.last_frame_t = self.frame.t;
            (self.observe)(Observation::Frame(c.next_index()), &self.frame);
            self.summary.frames += 1;
            c.advance();
        }
    }
}

impl Controller for PairRun<'_, '_> {
    fn propose(&mut self, t: f64) -> Option<(f64, bool)> {
        let t_end = self.options.t_end;
        // NaN ends the run too.
        if t.partial_cmp(&t_end) != Some(std::cmp::Ordering::Less) {
            return None;
        }
        let mut last = false;
        // Land on t_end, and do not leave a sliver for a last step (`dopri5.f`: 1.01 h).
        if t + 1.01 * self.h >= t_end {
            self.h = t_end - t;
            last = true;
        }
        Some((self.h, last))
    }

    fn bound(&mut self, t: f64, h: f64) -> Result<(), StepError> {
        self.budget.attempt(t, h, self.options.dt_floor)
    }

    fn fail(&mut self, failure: StepError) {
        self.summary.failure = Some(failure);
    }

    fn try_step(&mut self, t: f64, h: f64, last: bool) -> Tried {
        let m = self.method;
        let report = m.trial_step(
            &mut self.cache,
            &self.ode,
            t,
            &self.y0,
            &mut self.y1,
            h,
            self.first_known,
        );
        self.first_known = true;
        let tol = self.options.tolerances;
        let err = m.error_norm(&self.cache, &self.y0, &self.y1, h, tol.rtol(), tol.atol());
        // A NaN error (non-finite trial) is a rejection.
        if err.is_nan() || err > 1.0 {
            self.summary.rejected_steps += 1;
            self.in_a_row += 1;
            if self.in_a_row > self.options.max_rejections {
                self.fail(StepError::TooManyRejections {
                    t,
                    dt: h,
                    rejections: self.in_a_row,
                });
                return Tried::Stopped;
            }
            self.h = self.controller.reject(err, h);
            return Tried::Rejected;
        }
        self.in_a_row = 0;
        let t_new = if last { self.options.t_end } else { t + h };
        if !self.accept(t, t_new, h, last, report.end_potential) {
            return Tried::Stopped;
        }
        self.first_known = self.fsal;
        self.h = self.controller.accept(err, h).min(self.h_max);
        Tried::Accepted { t_new }
    }

    /// The end frame, the step range, the counts.
    fn finish(&mut self, t: f64) {
        let t_end = self.options.t_end;
        let stopped = self.summary.failure.is_some() || self.watch.non_finite;
        if let Some(c) = self.clock.as_ref() {
            // The end state when it is not on the frame grid (the writer's last frame).
            if !stopped && t == t_end && self.last_frame_t < t_end {
                (self.observe)(Observation::Frame(c.next_index()), self.state);
                self.summary.frames += 1;
            }
        }
        let s = &mut self.summary;
        if s.accepted_steps == 1 {
            s.dt_min = s.dt_max;
        } else if s.dt_min == f64::INFINITY {
            s.dt_min = self.last_short.unwrap_or(0.0);
        }
        if s.accepted_steps == 0 {
            s.dt_min = 0.0;
        }
        s.force_evals = self.cache.rhs_evals;
    }
}
