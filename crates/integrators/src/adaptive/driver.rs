use super::{FrameClock, PiController, StiffnessDetector, StiffnessReport, Tolerances};
use crate::error::AdaptiveError;
use crate::{
    pair_names, ExplicitRk, IntegratorError, ParticleOde, StepError, DEFAULT_MAX_STEPS,
    ENERGY_RISE_FACTOR,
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
        self.diverged_step.is_some() || self.failure.is_some()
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
    let Some(pair) = &method.tableau.embedded else {
        return Err(IntegratorError::NotAdaptive {
            name: method.tableau.name.into(),
            pairs: pair_names().join(", "),
        }
        .into());
    };
    let n = system.dof();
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
    let frames_wanted = options.frame_interval.is_some();
    if frames_wanted && pair.dense.is_none() {
        return Err(IntegratorError::BadTableau {
            name: method.tableau.name.into(),
            problem: "no dense output for frames".into(),
        }
        .into());
    }
    let ode = ParticleOde { system };
    let dim = 2 * n;
    let t0 = state.t;
    let t_end = options.t_end;
    let (rtol, atol) = (options.tolerances.rtol(), options.tolerances.atol());
    let dt_max = options.dt_max.unwrap_or(f64::INFINITY).min(t_end - t0);
    let mut cache = method.cache(dim);
    let mut y0 = vec![0.0; dim];
    let mut y1 = vec![0.0; dim];
    let mut dense = vec![0.0; if frames_wanted { dim } else { 0 }];
    y0[..n].copy_from_slice(&state.x);
    y0[n..].copy_from_slice(&state.v);
    let mut trial = state.clone();
    let mut frame = state.clone();
    let mut controller = options
        .controller
        .unwrap_or_else(|| PiController::for_method(method));
    let mut detector = pair.stiffness.map(|s| StiffnessDetector::new(s.limit));
    let mut clock = options
        .frame_interval
        .map(|every| FrameClock::new(t0, every));
    let e0 = system.total_energy(state);
    let mut summary = AdaptiveSummary {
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
        energy_initial: e0,
        energy_final: e0,
        energy_max: e0,
        failure: None,
    };
    observe(Observation::Step(0), state);
    if frames_wanted {
        observe(Observation::Frame(0), state);
        summary.frames = 1;
    }
    if t_end.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
        return Ok(summary);
    }
    let mut h = match options.initial_dt {
        Some(dt) => dt.min(dt_max),
        None => method.initial_step(&mut cache, &ode, t0, &y0, rtol, atol, dt_max),
    };
    summary.first_dt = h;
    // `initial_step` leaves f(t0, y0) as the first stage.
    let mut first_known = options.initial_dt.is_none();
    let mut t = t0;
    let mut in_a_row = 0;
    let mut attempts = 0;
    let mut last_short = None;
    let mut last_frame_t = t0;
    while t < t_end {
        let mut last = false;
        // Land on t_end, and do not leave a sliver for a last step (`dopri5.f`: 1.01 h).
        if t + 1.01 * h >= t_end {
            h = t_end - t;
            last = true;
        }
        let floor = options.dt_floor.max(16.0 * f64::EPSILON * t.abs());
        // NaN fails too.
        if h.is_nan() || h < floor {
            summary.failure = Some(StepError::StepSizeTooSmall { t, dt: h, floor });
            break;
        }
        if attempts >= options.max_steps {
            summary.failure = Some(StepError::StepBudgetExhausted { t, dt: h, attempts });
            break;
        }
        attempts += 1;
        let report = method.trial_step(&mut cache, &ode, t, &y0, &mut y1, h, first_known);
        first_known = true;
        let err = method.error_norm(&cache, &y0, &y1, h, rtol, atol);
        // A NaN error (non-finite trial) is a rejection.
        if err.is_nan() || err > 1.0 {
            summary.rejected_steps += 1;
            in_a_row += 1;
            if in_a_row > options.max_rejections {
                summary.failure = Some(StepError::TooManyRejections {
                    t,
                    dt: h,
                    rejections: in_a_row,
                });
                break;
            }
            h = controller.reject(err, h);
            continue;
        }
        in_a_row = 0;
        let t_new = if last { t_end } else { t + h };
        trial.x.copy_from_slice(&y1[..n]);
        trial.v.copy_from_slice(&y1[n..]);
        trial.t = t_new;
        let energy = match report.end_potential {
            Some(u) => system.kinetic_energy(&trial) + u,
            None => system.total_energy(&trial),
        };
        if !energy.is_finite() {
            summary.non_finite = true;
            summary
                .diverged_step
                .get_or_insert(summary.accepted_steps + 1);
            summary.diverged_time.get_or_insert(t_new);
            break;
        }
        summary.accepted_steps += 1;
        let k = summary.accepted_steps;
        if last && k > 1 {
            last_short = Some(h);
        } else {
            summary.dt_min = summary.dt_min.min(h);
        }
        summary.dt_max = summary.dt_max.max(h);
        summary.energy_final = energy;
        summary.energy_max = summary.energy_max.max(energy);
        if let Some(scale) = options.energy_scale {
            if summary.diverged_step.is_none() && energy - e0 > ENERGY_RISE_FACTOR * scale {
                summary.diverged_step = Some(k);
                summary.diverged_time = Some(t_new);
            }
        }
        if let Some(d) = detector.as_mut() {
            if let Some(hl) = method.stiffness_estimate(&cache, &y1, h) {
                if let Some(found) = d.observe(hl, t_new, h) {
                    summary.stiffness_detected = true;
                    summary.stiffness = Some(found);
                }
            }
        }
        if let Some(c) = clock.as_mut() {
            while c.due_by(t_new) {
                let tf = c.next_time();
                if tf >= t_new {
                    // On the step's end: the step's own state, no interpolation error.
                    frame.clone_from(&trial);
                } else {
                    let theta = ((tf - t) / h).clamp(0.0, 1.0);
                    method.dense_output(&cache, &y0, h, theta, &mut dense);
                    frame.x.copy_from_slice(&dense[..n]);
                    frame.v.copy_from_slice(&dense[n..]);
                }
                frame.t = tf.min(t_new);
                last_frame_t = frame.t;
                observe(Observation::Frame(c.next_index()), &frame);
                summary.frames += 1;
                c.advance();
            }
        }
        std::mem::swap(state, &mut trial);
        std::mem::swap(&mut y0, &mut y1);
        method.reuse_last_stage(&mut cache);
        first_known = pair.fsal;
        observe(Observation::Step(k), state);
        h = controller.accept(err, h).min(dt_max);
        t = t_new;
    }
    if let Some(c) = clock.as_ref() {
        // The end state when it is not on the frame grid (the writer's last frame).
        if summary.failure.is_none() && !summary.non_finite && t == t_end && last_frame_t < t_end {
            observe(Observation::Frame(c.next_index()), state);
            summary.frames += 1;
        }
    }
    if summary.accepted_steps == 1 {
        summary.dt_min = summary.dt_max;
    } else if summary.dt_min == f64::INFINITY {
        summary.dt_min = last_short.unwrap_or(0.0);
    }
    if summary.accepted_steps == 0 {
        summary.dt_min = 0.0;
    }
    summary.force_evals = cache.rhs_evals;
    Ok(summary)
}
