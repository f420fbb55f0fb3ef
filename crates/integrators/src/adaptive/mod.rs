//! Error-controlled steps of the embedded pairs: a PI step-size controller, the
//! error-controlled schedule of the stepping loop (beside [`simulate`](crate::simulate)'s
//! fixed dt), dense output at frame times and the stiffness test. Derivations and sources: `docs/methods.md`, section "Error-controlled steps".
mod controller;
mod dense;
mod driver;
mod stiffness;

pub use controller::{PiController, Tolerances};
pub use dense::FrameClock;
pub use driver::{
    simulate_adaptive, AdaptiveOptions, AdaptiveSummary, Observation, DEFAULT_DT_FLOOR,
    DEFAULT_MAX_REJECTIONS,
};
pub use stiffness::{StiffnessDetector, StiffnessReport, STIFF_STEPS_TO_REPORT};
