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
mod projective_dynamics;
mod registry;
mod simulation;
mod spring_constraints;
mod symplectic_euler;
mod tableau;
mod velocity_verlet;
mod xpbd;

// Methods: the trait every method implements, the methods, and the registry that finds them
// by their CLI names.
pub use explicit_rk::ExplicitRk;
pub use implicit::{BackwardEuler, Bdf2, ImplicitMidpoint, LinearizedBackwardEuler};
pub use method::{Integrator, MethodInfo, MethodKind, Stepper};
pub use projective_dynamics::{Acceleration, ProjectiveDynamics};
pub use registry::{by_name, by_name_configured, registry, registry_configured};
pub use registry::{
    by_name_with, by_name_with_tangent, registry_with, registry_with_tangent, MethodSettings,
};
pub use registry::{embedded_pair, embedded_pairs, method_names, pair_names};
pub use symplectic_euler::SymplecticEuler;
pub use velocity_verlet::VelocityVerlet;
pub use xpbd::{ConstraintOrder, Xpbd, DEFAULT_XPBD_ORDER};

// Options: how the implicit methods solve, the tangent, the error control of the pairs,
// projective dynamics' constants.
pub use adaptive::{PiController, Tolerances};
pub use implicit::MAX_COEFFICIENT_CHANGE;
pub use implicit::{implicit_newton_options, ImplicitOptions, LinearSolverChoice, TangentMode};
pub use implicit::{LAGGED_CG_TOLERANCE, LAGGED_MAX_BACKOFF, LAGGED_MAX_CG_ITERATIONS};
pub use projective_dynamics::{CHEBYSHEV_CALIBRATION_ITERATIONS, CHEBYSHEV_MAX_RADIUS};
pub use projective_dynamics::{CHEBYSHEV_RELAXATION, LBFGS_HISTORY};
pub use timestep_newton::NewtonOptions;

// Errors.
pub use error::{readable_number, AdaptiveError, IntegratorError, StepError};

// Limits: the work bounds of a run and the divergence watch.
pub use adaptive::{DEFAULT_DT_FLOOR, DEFAULT_MAX_REJECTIONS};
pub use simulation::{planned_steps, step_count, steps_to_cover, DivergenceWatch};
pub use simulation::{DEFAULT_MAX_STEPS, ENERGY_RISE_FACTOR};

// Running: one schedule (fixed dt or error-controlled) through one entry, with the older
// entries of each schedule; what a run reports and shows its observer.
pub use adaptive::{simulate_adaptive, AdaptiveOptions, AdaptiveSummary, Observation};
pub use adaptive::{FrameClock, StiffnessDetector, StiffnessReport, STIFF_STEPS_TO_REPORT};
pub use simulation::{simulate, simulate_observed, ObservedEnergy, RunOptions, RunSummary};
pub use simulation::{
    simulate_scheduled, AdaptiveSchedule, RunPlan, Schedule, ScheduledSummary, Stepping,
};

// Energy accounting: the ledger of physical against numerical energy change.
pub use ledger::{EnergyLedger, LedgerStep, Quadrature};

// Building blocks of the methods: tableaus, the first-order form, steps and their reports.
pub use explicit_rk::{RkCache, TrialStep};
pub use implicit::TangentAssembler;
pub use method::{EvalStats, StepIntoReport, StepReport};
pub use ode::{OdeSystem, ParticleOde};
pub use tableau::{ButcherTableau, DenseOutput, EmbeddedPair, StiffnessTest};
