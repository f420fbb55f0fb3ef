//! Why a chart could not be written.
use std::path::Path;
use thiserror::Error;

/// Writing a chart failed (plotters' reason, with the file being written).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("plot {path}: {reason}")]
pub struct ChartError {
    /// File being written.
    pub path: String,
    /// What went wrong.
    pub reason: String,
}

impl ChartError {
    /// The error of writing `path`, for `reason`.
    pub fn new(path: &Path, reason: impl std::fmt::Display) -> Self {
        Self {
            path: path.display().to_string(),
            reason: reason.to_string(),
        }
    }
}
