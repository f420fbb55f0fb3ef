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
    /// A linear-solver choice was given for a method without Newton iterations.
    #[error("method '{name}' has no Newton iteration: --linear-solver applies to backward-euler, implicit-midpoint and bdf2 only")]
    NoLinearSolver {
        /// The method name.
        name: String,
    },
    /// A Butcher tableau's arrays do not fit together.
    #[error("Butcher tableau '{name}': {problem}")]
    BadTableau {
        /// Tableau name.
        name: String,
        /// What is wrong.
        problem: String,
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
    /// The time step is not a positive finite number.
    #[error("time step dt must be a positive finite number of seconds, got {dt}")]
    InvalidDt {
        /// The offending dt.
        dt: f64,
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
}
