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
    /// The dt-limit searches would ask for more steps than their limit
    /// (`MeasureOptions::max_search_steps`), counted before any run.
    #[error("the dt-limit search of {methods} method(s) on {scene} may take up to {} steps, more than the limit of {limit} steps", timestep_integrators::readable_number(*.steps))]
    TooManySteps {
        /// Scene name.
        scene: String,
        /// Methods searched.
        methods: usize,
        /// The bound on the steps of all searches ([`search_step_bound`](crate::search_step_bound), summed).
        steps: f64,
        /// The limit.
        limit: usize,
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

#[cfg(feature = "charts")]
impl From<timestep_charts::ChartError> for StabilityError {
    fn from(e: timestep_charts::ChartError) -> Self {
        StabilityError::Plot {
            path: e.path,
            reason: e.reason,
        }
    }
}
