use thiserror::Error;
use timestep_integrators::{IntegratorError, StepError};
use timestep_model::ModelError;
use timestep_scenes::SceneError;

/// Why a stability computation could not be done.
#[derive(Debug, Error)]
pub enum StabilityError {
    /// A method could not be set up.
    #[error(transparent)]
    Integrator(#[from] IntegratorError),
    /// A step of a probe failed (an implicit solve on a linear test problem).
    #[error("probe step failed: {0}")]
    Step(#[from] StepError),
    /// The test problem or a linearization could not be built.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A scene could not be rebuilt.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The method keeps more history than the probe handles (one previous step, BDF2).
    #[error("method '{method}' keeps {history} steps of history; probes handle at most 1")]
    History {
        /// Method name.
        method: String,
        /// Steps of history it reports.
        history: usize,
    },
    /// The scene has no free particle to analyse.
    #[error("scene '{scene}' has no free degree of freedom")]
    NothingFree {
        /// Scene name.
        scene: String,
    },
    /// Writing a plot failed.
    #[error("plot {path}: {reason}")]
    Plot {
        /// File being written.
        path: String,
        /// What went wrong.
        reason: String,
    },
}
