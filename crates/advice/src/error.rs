use thiserror::Error;
use timestep_integrators::IntegratorError;
use timestep_model::ModelError;
use timestep_precision::PrecisionError;
use timestep_stability::StabilityError;

/// Why advice could not be given.
#[derive(Debug, Error)]
pub enum AdviceError {
    /// The frame time is not a positive finite number.
    #[error("frame must be a finite number > 0 s, got {value}")]
    InvalidFrame {
        /// The value given (s).
        value: f64,
    },
    /// The tolerance is not a positive finite number.
    #[error("tolerance must be a finite number > 0 m, got {value}")]
    InvalidTolerance {
        /// The value given (m).
        value: f64,
    },
    /// Another option is out of range.
    #[error("{option} must be {expected}, got {value}")]
    InvalidOption {
        /// Option name, e.g. `safety`.
        option: &'static str,
        /// What it must be.
        expected: &'static str,
        /// The value given.
        value: f64,
    },
    /// The reference cannot tell errors at the tolerance apart: its own check difference is
    /// above `REFERENCE_SHARE` of the tolerance (its halvings ran out first).
    #[error(
        "tolerance {tolerance:e} m is finer than the reference resolves: {reference}; it \
         resolves tolerances down to {resolution:.3e} m (10x its check difference)"
    )]
    ToleranceBelowResolution {
        /// The tolerance asked for (m).
        tolerance: f64,
        /// The finest tolerance the reference resolves (m): its check / `REFERENCE_SHARE`.
        resolution: f64,
        /// The reference's description.
        reference: String,
    },
    /// The scene's initial state does not fit its system.
    #[error("initial state: {0}")]
    State(#[from] ModelError),
    /// A method could not be set up for the scene.
    #[error(transparent)]
    Integrator(#[from] IntegratorError),
    /// The spectrum, a predicted limit or a stability check failed.
    #[error(transparent)]
    Stability(#[from] StabilityError),
    /// The reference or an accuracy run failed.
    #[error(transparent)]
    Precision(#[from] PrecisionError),
}
