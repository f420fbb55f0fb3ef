use thiserror::Error;
use timestep_integrators::{readable_number, StepError};
use timestep_stability::StabilityError;

/// Why a work-precision computation could not be done.
#[derive(Debug, Error)]
pub enum PrecisionError {
    /// The reference could not be converged: every check run differed by more than allowed,
    /// or the runs diverged, down to the smallest dt tried.
    #[error(
        "scene '{scene}': no converged rk4 reference after {halvings} halvings down to dt = {dt:e} s \
         (check difference {check_difference:e} m, at most {allowed:e} m allowed)"
    )]
    ReferenceNotConverged {
        /// Scene name.
        scene: String,
        /// Halvings made.
        halvings: usize,
        /// Last reference dt tried (s).
        dt: f64,
        /// Last difference between the runs at dt and dt/2 (m); infinite when one diverged.
        check_difference: f64,
        /// Largest difference the options accept (m).
        allowed: f64,
    },
    /// A piece of work would take more steps than its limit, counted before any run.
    #[error(
        "{work} may take up to {} steps, more than the limit of {limit} steps (max_steps); \
         the most: {largest}, up to {} steps",
        readable_number(*.steps),
        readable_number(*.largest_steps)
    )]
    TooManySteps {
        /// The work, e.g. `work-precision of cloth-16`.
        work: String,
        /// Its most steps in all ([`WorkBound::total`](crate::WorkBound::total)).
        steps: f64,
        /// The limit.
        limit: usize,
        /// Its largest part, e.g. `the rk4 reference to t_end = 10 s`.
        largest: String,
        /// The most steps of that part.
        largest_steps: f64,
    },
    /// An option is out of range.
    #[error("{option} must be {expected}, got {value}")]
    InvalidOption {
        /// Option name, e.g. `budget`.
        option: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// A run's state does not match the scene (e.g. a reference for another scene).
    #[error("positions of length {found} given for a reference of length {expected}")]
    WrongLength {
        /// Length of the reference positions.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A run failed to start (bad dt) or a method could not be set up.
    #[error("{method} at dt = {dt:e} s: {source}")]
    Run {
        /// Method name.
        method: String,
        /// Step (s).
        dt: f64,
        /// What failed.
        source: RunFailure,
    },
    /// The stable-dt measurement or a chart failed.
    #[error(transparent)]
    Stability(#[from] StabilityError),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A cached reference or a points file could not be parsed.
    #[error("{path}: {source}")]
    Json {
        /// File (or `-` for a string).
        path: String,
        /// The parse error.
        source: serde_json::Error,
    },
}

/// What made a run fail before it could be judged.
#[derive(Debug, Error)]
pub enum RunFailure {
    /// The method could not be set up for the scene.
    #[error(transparent)]
    Setup(#[from] timestep_integrators::IntegratorError),
    /// `simulate` refused the run.
    #[error(transparent)]
    Step(#[from] StepError),
    /// `simulate_adaptive` refused the run.
    #[error(transparent)]
    Adaptive(#[from] timestep_integrators::AdaptiveError),
}
