//! Method advice for physics-based animation: given a scene, a frame time and optionally a
//! tolerance, which method with how many substeps per frame is cheapest, and why every other
//! candidate loses. From the scene's fastest mode (`timestep-stability`), a short measured
//! step cost per method on the scene itself, a stability check of the finalists and, with a
//! tolerance, a short work-precision run against a reference (`timestep-precision`).
//! How the advice is made and when to distrust it: `docs/advice.md`.
#![warn(missing_docs)]

mod accuracy;
mod advise;
mod cache;
mod candidate;
mod cost;
mod error;
mod limit;
mod options;
mod rank;
mod runs;
mod work;

pub use accuracy::{
    accuracy_t_end, default_tolerance, energy_split, AccuracyCheck, DEFAULT_TOLERANCE_SHARE,
    REFERENCE_SHARE,
};
pub use advise::{advise, advise_with, Advice, COST_RECHECK_FACTOR, NAMED_SPRINGS};
pub use cache::Calibration;
pub use candidate::{
    substeps_for, Accuracy, Candidate, Confirmation, EnergySplit, LimitSource, RunWork, Verdict,
};
pub use cost::{median, step_cost, CostFailure, CostSampling, StepCost};
pub use error::AdviceError;
pub use options::{AdviceOptions, DEFAULT_FRAME};
pub use rank::{limit_text, tie_noise, within_noise, MIN_COST_NOISE};
pub use work::advice_bound;

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
