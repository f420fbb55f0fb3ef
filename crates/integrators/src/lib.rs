//! Time integrators for particle systems: explicit Runge-Kutta tableaus, symplectic
//! methods and (with `timestep-newton`) implicit methods, all behind one [`Integrator`] trait.
//!
//! ```
//! use timestep_integrators::by_name;
//! use timestep_model::{Particles, Spring, SpringForce, State, System};
//! // The `oscillator` scene: p0 pinned, p1 (1 kg) on a linear spring k = 1.
//! let mut system = System::new(Particles::new(vec![1.0, 1.0], &[0]).unwrap());
//! system.add_force(SpringForce::new(vec![Spring::new(0, 1, 1.0, 0.0)])).unwrap();
//! let mut state = State::at_rest(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
//! let mut stepper = by_name("rk4").unwrap().init(&system).unwrap();
//! for _ in 0..100 {
//!     stepper.step(&system, &mut state, 0.01).unwrap();
//! }
//! assert!((state.x[3] - 1.0f64.cos()).abs() < 1e-9); // x1(t) = cos t
//! ```
#![warn(missing_docs)]

/// The workspace README's library example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct WorkspaceReadmeDoctests;

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

mod adaptive;
mod error;
mod explicit_rk;
mod implicit;
mod ledger;
mod method;
mod ode;
mod registry;
mod simulation;
mod symplectic_euler;
mod tableau;
mod velocity_verlet;

pub use adaptive::{
    simulate_adaptive, AdaptiveOptions, AdaptiveSummary, FrameClock, Observation, PiController,
    StiffnessDetector, StiffnessReport, Tolerances, DEFAULT_DT_FLOOR, DEFAULT_MAX_REJECTIONS,
    STIFF_STEPS_TO_REPORT,
};
pub use error::{readable_number, AdaptiveError, IntegratorError, StepError};
pub use explicit_rk::{ExplicitRk, RkCache, TrialStep};
pub use implicit::{implicit_newton_options, ImplicitOptions, TangentAssembler, TangentMode};
pub use implicit::{BackwardEuler, Bdf2, ImplicitMidpoint, LinearizedBackwardEuler};
pub use implicit::{LinearSolverChoice, MAX_COEFFICIENT_CHANGE};
pub use implicit::{LAGGED_CG_TOLERANCE, LAGGED_MAX_BACKOFF, LAGGED_MAX_CG_ITERATIONS};
pub use ledger::{EnergyLedger, LedgerStep, Quadrature};
pub use method::{
    EvalStats, Integrator, MethodInfo, MethodKind, StepIntoReport, StepReport, Stepper,
};
pub use ode::{OdeSystem, ParticleOde};
pub use registry::{
    by_name, by_name_configured, by_name_with, by_name_with_tangent, method_names, registry,
    MethodSettings,
};
pub use registry::{
    embedded_pair, embedded_pairs, pair_names, registry_configured, registry_with,
    registry_with_tangent,
};
pub use simulation::{
    planned_steps, simulate, simulate_observed, step_count, ObservedEnergy, RunOptions, RunSummary,
    DEFAULT_MAX_STEPS, ENERGY_RISE_FACTOR,
};
pub use simulation::{
    simulate_scheduled, AdaptiveSchedule, DivergenceWatch, RunPlan, Schedule, ScheduledSummary,
    Stepping,
};
pub use symplectic_euler::SymplecticEuler;
pub use tableau::{ButcherTableau, DenseOutput, EmbeddedPair, StiffnessTest};
pub use timestep_newton::NewtonOptions;
pub use velocity_verlet::VelocityVerlet;
