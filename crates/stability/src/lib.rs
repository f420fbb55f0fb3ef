//! Stability of the time integrators: regions and boundary intercepts probed through each
//! method's own step code, and the stable dt of a scene, predicted from its fastest mode and
//! measured by bisection on the nonlinear scene. Method and criteria: `docs/stability.md`.
//!
//! ```
//! use timestep_integrators::by_name;
//! use timestep_stability::{intercepts, Limit};
//! let rk4 = by_name("rk4").unwrap();
//! let i = intercepts(rk4.as_ref()).unwrap();
//! let imag = i.imag_limit.value().unwrap();
//! assert!((imag - 8f64.sqrt()).abs() < 1e-9); // |R(iy)| <= 1 up to 2 sqrt 2
//! let be = by_name("backward-euler").unwrap();
//! assert_eq!(intercepts(be.as_ref()).unwrap().oscillator_wdt_limit, Limit::Infinite);
//! ```
#![warn(missing_docs)]

#[cfg(feature = "charts")]
mod charts;
mod error;
mod limits;
mod measure;
mod modal;
mod plot;
mod probe;
mod region;

#[cfg(feature = "charts")]
pub use charts::{chart_methods, method_look, plot_lines, plot_log_log, plot_method, plot_overlay};
pub use error::StabilityError;
pub use limits::{
    axis_limit, intercepts, oscillator_limit, AxisSource, Intercepts, Limit, ScanOptions,
};
pub use measure::{
    check_run, dt_limits, horizon, measure_limit, measure_limit_up_to, method_dt_limit,
    predicted_dt, search_run_bound, search_step_bound, searches_step_bound, smallest_limit,
    DtLimitReport, Instability, LimitQuestion, MeasureOptions, Measured, MethodDtLimit, RunCheck,
};
pub use modal::{analyse, lanczos_largest, Eigenpair, Linearization, ModeAnalysis, Share};
pub use plot::{MethodRegions, PlotWindow};
pub use probe::{
    amplification, amplification_kc, analytic_r, first_order_method, method_history,
    oscillator_radius, oscillator_system, probed_r, spectral_radius_2x2, Amplification,
    ScalarTestOde, STABLE_TOL,
};
pub use region::{
    complex_radius, complex_region, contour, oscillator_region, ComplexRadius, RegionGrid,
};
/// The chart inputs, drawn by `timestep-charts` (re-exported: the plots here take them).
#[cfg(feature = "charts")]
pub use timestep_charts::{ChartLine, Edge, FlaggedPoint, LineChart, LogLogChart, LogLogSeries};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
