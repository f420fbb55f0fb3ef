//! What can go wrong while building a report.
use thiserror::Error;

/// An error of `timestep-report`, naming what was wrong.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The output directory cannot be created or written.
    #[error("--out {path}: {reason}")]
    OutDir {
        /// The directory.
        path: String,
        /// Why it is unusable.
        reason: String,
    },
    /// Writing a file of the report failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A standard scene could not be built.
    #[error("scene {name}: {source}")]
    Scene {
        /// Scene name.
        name: String,
        /// The scene error.
        source: timestep_scenes::SceneError,
    },
    /// A work-precision sweep failed.
    #[error(transparent)]
    Precision(#[from] timestep_precision::PrecisionError),
    /// A stability computation or plot failed.
    #[error(transparent)]
    Stability(#[from] timestep_stability::StabilityError),
    /// A method could not be set up.
    #[error(transparent)]
    Integrator(#[from] timestep_integrators::IntegratorError),
    /// A run could not start (bad dt or state).
    #[error(transparent)]
    Step(#[from] timestep_integrators::StepError),
    /// The JSON summary could not be written.
    #[error("JSON summary: {0}")]
    Json(#[from] serde_json::Error),
}

/// A chart that could not be written is reported as the stability crate's plot error
/// (`plot PATH: REASON`), as before the charts had a crate of their own.
impl From<timestep_charts::ChartError> for ReportError {
    fn from(e: timestep_charts::ChartError) -> Self {
        ReportError::Stability(timestep_stability::StabilityError::Plot {
            path: e.path,
            reason: e.reason,
        })
    }
}
