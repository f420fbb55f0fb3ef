//! What the advice is asked for (frame, tolerance) and how hard it looks.
use crate::{AdviceError, CostSampling};
use std::path::PathBuf;
use timestep_stability::MeasureOptions;

/// The default frame time (s): 60 frames per second.
pub const DEFAULT_FRAME: f64 = 1.0 / 60.0;

/// How advice is made. Every field has a range, an effect and a default (`Default`).
#[derive(Debug, Clone, PartialEq)]
pub struct AdviceOptions {
    /// Time (s) of one frame, stepped as `substeps` equal steps (default 1/60 s); > 0.
    pub frame: f64,
    /// Largest position error (m) at the end of the accuracy run, against a converged
    /// reference (default `None`: no accuracy check, stability and cost decide); > 0.
    pub tolerance: Option<f64>,
    /// Fraction of the stable dt (measured, else predicted) a step may use (default 0.9, in
    /// (0, 1]): `substeps = ceil(frame / (safety * stable_dt))`. Lower is safer and costlier.
    pub safety: f64,
    /// Most substeps per frame a candidate may need (default 1000); more is a loss without
    /// a cost measurement.
    pub max_substeps: usize,
    /// How each candidate's step cost is measured, one candidate at a time (default: 2
    /// untimed steps, then the median of 5 samples of at least 5 ms each, at most 1 s).
    pub cost: CostSampling,
    /// Measure the stable dt by the search of `dt-limit` (for every method predicted "inf",
    /// and for each finalist) and confirm a finalist's stability at its dt with one
    /// classification run of `dt-limit` (default true). Off, the predicted limit alone
    /// decides (cheaper, less safe).
    pub confirm: bool,
    /// Doublings of the substeps a finalist gets when its confirmation run is unstable
    /// (default 2: an implicit method is tried at 1, 2 and 4 substeps).
    pub retries: usize,
    /// How confirmation runs are classified (the options of `timestep dt-limit`).
    pub measure: MeasureOptions,
    /// Length (s) of the accuracy run (default `None`: the scene's `t_end`), rounded to a
    /// whole number of frames (at least one).
    pub accuracy_t_end: Option<f64>,
    /// Most steps the advice may take, counted before any run by
    /// [`advice_bound`](crate::advice_bound) (default 1e9, `DEFAULT_MAX_STEPS`); more is
    /// `PrecisionError::TooManySteps`.
    pub max_steps: usize,
    /// Where calibrated step costs, measured limits and references are kept between runs
    /// (default `None`: nothing kept, every run measures afresh). With a folder, a rerun on
    /// the same machine and binary reads the same costs and gives the same ranking.
    pub cache_dir: Option<PathBuf>,
    /// Measure the step costs again and replace the cached ones (default false).
    pub recalibrate: bool,
}

impl Default for AdviceOptions {
    fn default() -> Self {
        Self {
            frame: DEFAULT_FRAME,
            tolerance: None,
            safety: 0.9,
            max_substeps: 1000,
            cost: CostSampling {
                warmup_steps: 2,
                samples: 5,
                min_sample_seconds: 5e-3,
                budget_seconds: 1.0,
            },
            confirm: true,
            retries: 2,
            measure: MeasureOptions::default(),
            accuracy_t_end: None,
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
            cache_dir: None,
            recalibrate: false,
        }
    }
}

impl AdviceOptions {
    /// Check every field; the first bad one is the error.
    pub fn validate(&self) -> Result<(), AdviceError> {
        if !(self.frame.is_finite() && self.frame > 0.0) {
            return Err(AdviceError::InvalidFrame { value: self.frame });
        }
        if let Some(value) = self.tolerance {
            if !(value.is_finite() && value > 0.0) {
                return Err(AdviceError::InvalidTolerance { value });
            }
        }
        let invalid = |option, expected, value| AdviceError::InvalidOption {
            option,
            expected,
            value,
        };
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return Err(invalid("safety", "in (0, 1]", self.safety));
        }
        if self.max_substeps == 0 {
            return Err(invalid("max_substeps", "a whole number >= 1", 0.0));
        }
        if self.cost.samples == 0 {
            return Err(invalid("cost.samples", "a whole number >= 1", 0.0));
        }
        for (option, value) in [
            ("cost.min_sample_seconds", self.cost.min_sample_seconds),
            ("cost.budget_seconds", self.cost.budget_seconds),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(invalid(option, "a finite number >= 0 s", value));
            }
        }
        if let Some(t) = self.accuracy_t_end {
            if !(t.is_finite() && t > 0.0) {
                return Err(invalid("accuracy_t_end", "a finite number > 0 s", t));
            }
        }
        Ok(())
    }
}
