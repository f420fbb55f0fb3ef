use thiserror::Error;
use timestep_model::ModelError;

/// Why an integrator could not be set up.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegratorError {
    /// No method has this name.
    #[error("unknown method '{name}'; valid methods: {valid}")]
    UnknownMethod {
        /// The name given.
        name: String,
        /// The valid names, comma-separated.
        valid: String,
    },
    /// A tangent mode was given for a method that solves no linear system.
    #[error("method '{name}' is explicit: a tangent applies to the implicit methods only (backward-euler, linearized-backward-euler, implicit-midpoint, bdf2)")]
    NoTangent {
        /// The method name.
        name: String,
    },
    /// A tangent mode was given for an implicit method that assembles none (XPBD, projective
    /// dynamics).
    #[error("method '{name}' assembles no tangent: a tangent applies to backward-euler, linearized-backward-euler, implicit-midpoint and bdf2")]
    NoTangentAssembled {
        /// The method name.
        name: String,
    },
    /// A linear-solver choice was given for a method without Newton iterations (or
    /// `full-newton` for linearized backward Euler, which solves once per step).
    #[error("method '{name}' has no Newton iteration: --linear-solver applies to backward-euler, implicit-midpoint and bdf2, and direct, mixed or lagged to linearized-backward-euler")]
    NoLinearSolver {
        /// The method name.
        name: String,
    },
    /// A thread count was given for a method with no threaded work (projective dynamics).
    #[error("method '{name}' has no threaded work: --threads applies to the explicit and symplectic methods and the pairs (spring kernels), backward-euler, linearized-backward-euler, implicit-midpoint, bdf2 (kernels and factorizations) and xpbd")]
    NoThreads {
        /// The method name.
        name: String,
    },
    /// An iteration count for a method that does not iterate a fixed number of times.
    #[error("method '{name}' iterates no fixed number of times: --iterations applies to xpbd and projective-dynamics")]
    NoIterations {
        /// The method given.
        name: String,
    },
    /// An iteration count of zero.
    #[error("method '{name}': iterations must be at least 1, not 0")]
    ZeroIterations {
        /// The method given.
        name: &'static str,
    },
    /// An acceleration for a method without one.
    #[error("method '{name}' has no acceleration: --accelerate applies to projective-dynamics")]
    NoAcceleration {
        /// The method given.
        name: String,
    },
    /// Tethers for a method other than XPBD.
    #[error("method '{name}' has no tethers: --tethers applies to xpbd")]
    NoTethers {
        /// The method given.
        name: String,
    },
    /// A tether slack that is not a finite number >= 1.
    #[error("tether slack must be a finite number >= 1, got {slack}")]
    BadTetherSlack {
        /// The slack given.
        slack: f64,
    },
    /// Tethers on a system without a pinned particle to tie them to.
    #[error("tethers need a pinned particle: the system has none")]
    TethersWithoutPins,
    /// A constraint order for a method other than XPBD.
    #[error("method '{name}' has no constraint order: --order applies to xpbd")]
    NoOrder {
        /// The method given.
        name: String,
    },
    /// A thread count of zero.
    #[error("threads must be at least 1, not 0")]
    ZeroThreads,
    /// A Butcher tableau's arrays do not fit together.
    #[error("Butcher tableau '{name}': {problem}")]
    BadTableau {
        /// Tableau name.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// An error tolerance is not a finite number in its range (`rtol > 0`, `atol >= 0`).
    #[error("{name} must be a finite number {requirement}, got {value}")]
    InvalidTolerance {
        /// `rtol` or `atol`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range, in words (`> 0`, `>= 0`).
        requirement: &'static str,
    },
    /// Error-controlled steps were asked of a method without an error estimate.
    #[error("method '{name}' has no error estimate: tolerances apply to the embedded pairs only ({pairs})")]
    NotAdaptive {
        /// The method name.
        name: String,
        /// The embedded pairs, comma-separated.
        pairs: String,
    },
    /// The system cannot be handled (e.g. nothing is free to move, for an implicit method).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The implicit solver could not be set up.
    #[error("solver set-up failed: {0}")]
    Solver(String),
}

/// Why a step failed; the state is left as it was before the step.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StepError {
    /// The time step is not a positive finite number, or is too small to advance time
    /// (`t + dt == t` in f64) at a time the run reaches.
    #[error("{}", invalid_dt_message(*.dt, *.at_time))]
    InvalidDt {
        /// The offending dt.
        dt: f64,
        /// A time (s) the run reaches where `t + dt == t`; `None` when dt is not positive and finite.
        at_time: Option<f64>,
    },
    /// A run would take more steps than its limit (`RunOptions::max_steps`).
    #[error("the run needs {} steps of dt = {} s from t = {} s to t_end = {} s, more than the limit of {limit} steps (max_steps)", readable_number(*.steps), readable_number(*.dt), readable_number(*.t_start), readable_number(*.t_end))]
    TooManySteps {
        /// Steps the run needs, `ceil((t_end - t_start) / dt)` (a float: it may exceed any integer type).
        steps: f64,
        /// The limit.
        limit: usize,
        /// Step (s).
        dt: f64,
        /// Start time (s).
        t_start: f64,
        /// End time (s).
        t_end: f64,
    },
    /// The state does not fit the system the stepper was set up for.
    #[error("{what}: expected length {expected}, found {found}")]
    DimensionMismatch {
        /// Which array.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// The implicit solve failed even after the half-step retries.
    #[error(
        "implicit step at t = {t} s with dt = {dt} s failed after {retries} retries: {reason}"
    )]
    SolveFailed {
        /// Time at the start of the step (s).
        t: f64,
        /// Step size (s).
        dt: f64,
        /// Half-step retries made.
        retries: usize,
        /// The last solver error.
        reason: String,
    },

    /// An error-controlled step fell below the floor (the error test keeps failing).
    #[error("step size {} s at t = {} s is below the floor of {} s: the error estimate cannot be met", readable_number(*.dt), readable_number(*.t), readable_number(*.floor))]
    StepSizeTooSmall {
        /// Time at the start of the step (s).
        t: f64,
        /// The step size asked for (s).
        dt: f64,
        /// The floor (s).
        floor: f64,
    },
    /// An error-controlled step was rejected too many times in a row.
    #[error("step at t = {} s rejected {rejections} times in a row (last dt = {} s)", readable_number(*.t), readable_number(*.dt))]
    TooManyRejections {
        /// Time at the start of the step (s).
        t: f64,
        /// The last step size tried (s).
        dt: f64,
        /// Rejections in a row.
        rejections: usize,
    },
    /// An error-controlled run used up its budget of step attempts (`max_steps`).
    #[error("error-controlled run stopped at t = {} s after {attempts} step attempts (max_steps), last dt = {} s", readable_number(*.t), readable_number(*.dt))]
    StepBudgetExhausted {
        /// Time reached (s).
        t: f64,
        /// Last step size (s).
        dt: f64,
        /// Accepted and rejected steps taken.
        attempts: usize,
    },
}

fn invalid_dt_message(dt: f64, at_time: Option<f64>) -> String {
    match at_time {
        None => format!("time step dt must be a positive finite number of seconds, got {dt}"),
        Some(t) => format!(
            "time step dt = {} s is too small to advance time at t = {} s (t + dt == t in f64)",
            readable_number(dt),
            readable_number(t)
        ),
    }
}

/// A number as Rust prints it when `1e-4 <= |x| < 1e15` (or 0), else in scientific notation
/// (`1e-300`, not three hundred zeros): for messages that quote dt, t and step counts.
pub fn readable_number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e15).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Why an error-controlled run could not start.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AdaptiveError {
    /// The method or the options do not fit (no error estimate, bad tolerance).
    #[error(transparent)]
    Setup(#[from] IntegratorError),
    /// The initial step or the state does not fit.
    #[error(transparent)]
    Step(#[from] StepError),
}
