use crate::{
    Acceleration, BackwardEuler, Bdf2, ExplicitRk, ImplicitMidpoint, ImplicitOptions, Integrator,
    IntegratorError, LinearSolverChoice, LinearizedBackwardEuler, MethodKind, ProjectiveDynamics,
    SymplecticEuler, TangentMode, VelocityVerlet, Xpbd,
};
use crate::{ConstraintOrder, DEFAULT_XPBD_ORDER};

/// Every method, in the order they are listed: explicit, symplectic, then implicit.
/// A new method appears in the CLI by being added here.
pub fn registry() -> Vec<Box<dyn Integrator>> {
    registry_configured(&MethodSettings::default())
}

/// The registry with the implicit methods set to `tangent` (their defaults when `None`).
pub fn registry_with_tangent(tangent: Option<TangentMode>) -> Vec<Box<dyn Integrator>> {
    registry_configured(&MethodSettings::of(tangent, None))
}

/// The registry with the implicit methods set to `tangent` and the Newton methods and
/// linearized backward Euler to `linear_solver` (their defaults when `None`).
pub fn registry_with(
    tangent: Option<TangentMode>,
    linear_solver: Option<LinearSolverChoice>,
) -> Vec<Box<dyn Integrator>> {
    registry_configured(&MethodSettings::of(tangent, linear_solver))
}

/// What `timestep run` can set on the implicit methods; each `None` keeps every method's own
/// default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MethodSettings {
    /// The tangent the implicit methods assemble (`--tangent`).
    pub tangent: Option<TangentMode>,
    /// How the linear systems are solved (`--linear-solver`).
    pub linear_solver: Option<LinearSolverChoice>,
    /// Threads of the Cholesky factorizations (`--threads`; the same bits for any count).
    pub threads: Option<usize>,
    /// Iterations per step of XPBD and projective dynamics (`--iterations`).
    pub iterations: Option<usize>,
    /// Projective dynamics' acceleration (`--accelerate`).
    pub accelerate: Option<Acceleration>,
    /// XPBD's tether slack (`--tethers`; finite, >= 1).
    pub tethers: Option<f64>,
    /// XPBD's constraint order (`--order`).
    pub order: Option<ConstraintOrder>,
}

impl MethodSettings {
    /// A tangent and a linear solver, every other setting at the methods' defaults.
    pub fn of(tangent: Option<TangentMode>, linear_solver: Option<LinearSolverChoice>) -> Self {
        Self {
            tangent,
            linear_solver,
            ..Self::default()
        }
    }
}

/// The registry with the implicit methods set as `settings` says (one of the registry's two
/// functions; every other `registry*` is a wrapper kept for compatibility).
pub fn registry_configured(settings: &MethodSettings) -> Vec<Box<dyn Integrator>> {
    let MethodSettings {
        tangent,
        linear_solver,
        threads,
        iterations,
        accelerate,
        tethers,
        order,
    } = *settings;
    let defaults = ImplicitOptions::default();
    let options = ImplicitOptions {
        tangent: tangent.unwrap_or(defaults.tangent),
        linear_solver: linear_solver.unwrap_or(defaults.linear_solver),
        threads: threads.unwrap_or(defaults.threads),
        ..defaults
    };
    let linearized = LinearizedBackwardEuler::default();
    let linearized = LinearizedBackwardEuler {
        tangent: tangent.unwrap_or(linearized.tangent),
        threads: threads.unwrap_or(linearized.threads),
        ..linearized
    };
    // `full-newton` does not apply: left at the default, which `by_name_configured` reports.
    let linearized = linear_solver
        .and_then(|choice| linearized.with_linear_solver(choice))
        .unwrap_or(linearized);
    vec![
        Box::new(ExplicitRk::forward_euler()),
        Box::new(SymplecticEuler),
        Box::new(ExplicitRk::heun()),
        Box::new(ExplicitRk::midpoint()),
        Box::new(ExplicitRk::rk4()),
        Box::new(VelocityVerlet),
        Box::new(BackwardEuler { options }),
        Box::new(linearized),
        Box::new(ImplicitMidpoint {
            options: ImplicitOptions {
                newton: ImplicitOptions::midpoint().newton,
                ..options
            },
        }),
        Box::new(Bdf2 { options }),
        Box::new(Xpbd {
            iterations: iterations.unwrap_or(Xpbd::default().iterations),
            tethers,
            order: order.unwrap_or(DEFAULT_XPBD_ORDER),
            threads,
        }),
        Box::new(ProjectiveDynamics {
            iterations: iterations.unwrap_or(ProjectiveDynamics::default().iterations),
            accelerate: accelerate.unwrap_or_default(),
        }),
    ]
}

/// The embedded pairs (`bs3`, `dopri5`, `tsit5`): error-controlled steps through
/// [`simulate_adaptive`](crate::simulate_adaptive); as [`Integrator`]s they step at a fixed
/// dt with their higher-order weights. Not in [`registry`], whose methods every fixed-dt
/// command (report, sweeps, benches) runs; [`by_name`] finds them.
pub fn embedded_pairs() -> Vec<ExplicitRk> {
    vec![ExplicitRk::bs3(), ExplicitRk::dopri5(), ExplicitRk::tsit5()]
}

/// The embedded pair with this CLI name, if it is one.
pub fn embedded_pair(name: &str) -> Option<ExplicitRk> {
    embedded_pairs()
        .into_iter()
        .find(|m| m.tableau.name == name)
}

/// CLI names of the embedded pairs.
pub fn pair_names() -> Vec<&'static str> {
    embedded_pairs().iter().map(|m| m.tableau.name).collect()
}

/// The method with this CLI name, its tangent set when `tangent` is given (implicit
/// methods only: an explicit method with a tangent is `IntegratorError::NoTangent`).
pub fn by_name_with_tangent(
    name: &str,
    tangent: Option<TangentMode>,
) -> Result<Box<dyn Integrator>, IntegratorError> {
    by_name_configured(name, &MethodSettings::of(tangent, None))
}

/// The method with this CLI name, its tangent and linear solver set when given (a linear
/// solver for a method without Newton iterations is `IntegratorError::NoLinearSolver`).
pub fn by_name_with(
    name: &str,
    tangent: Option<TangentMode>,
    linear_solver: Option<LinearSolverChoice>,
) -> Result<Box<dyn Integrator>, IntegratorError> {
    by_name_configured(name, &MethodSettings::of(tangent, linear_solver))
}

/// The method with this CLI name, set as `settings` says (the registry's other function;
/// every other `by_name*` is a wrapper kept for compatibility). A setting the method has no use
/// for is an error: a tangent for an explicit method `NoTangent`, a linear solver for a method
/// without Newton iterations `NoLinearSolver`, threads for projective dynamics (its own spring
/// passes, no force kernel or factorization) `NoThreads`, tethers or an order for a method
/// other than XPBD `NoTethers`, `NoOrder`; zero threads is `ZeroThreads`, a tether slack that
/// is not finite and >= 1 `BadTetherSlack`.
pub fn by_name_configured(
    name: &str,
    settings: &MethodSettings,
) -> Result<Box<dyn Integrator>, IntegratorError> {
    if settings.threads == Some(0) {
        return Err(IntegratorError::ZeroThreads);
    }
    let method = registry_configured(settings)
        .into_iter()
        .find(|m| m.info().name == name)
        .or_else(|| embedded_pair(name).map(|m| Box::new(m) as Box<dyn Integrator>))
        .ok_or_else(|| IntegratorError::UnknownMethod {
            name: name.into(),
            valid: method_names()
                .into_iter()
                .chain(pair_names())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    if settings.tangent.is_some() && method.info().kind != MethodKind::Implicit {
        return Err(IntegratorError::NoTangent { name: name.into() });
    }
    if settings.tangent.is_some() && method.tangent().is_none() {
        return Err(IntegratorError::NoTangentAssembled { name: name.into() });
    }
    if settings.iterations == Some(0) {
        return Err(IntegratorError::ZeroIterations {
            name: method.info().name,
        });
    }
    if settings.iterations.is_some() && method.iterations().is_none() {
        return Err(IntegratorError::NoIterations { name: name.into() });
    }
    if settings.accelerate.is_some() && method.acceleration().is_none() {
        return Err(IntegratorError::NoAcceleration { name: name.into() });
    }
    if settings.linear_solver.is_some() && method.linear_solver().is_none() {
        return Err(IntegratorError::NoLinearSolver { name: name.into() });
    }
    // Threads split the spring kernels of every method that evaluates the forces, and the
    // factorizations of the implicit ones; xpbd and projective dynamics run their own passes.
    if settings.threads.is_some() && method.threads().is_none() && method.iterations().is_some() {
        return Err(IntegratorError::NoThreads { name: name.into() });
    }
    if settings.tethers.is_some() && method.constraint_order().is_none() {
        return Err(IntegratorError::NoTethers { name: name.into() });
    }
    crate::xpbd::check_tether_slack(settings.tethers)?;
    if settings.order.is_some() && method.constraint_order().is_none() {
        return Err(IntegratorError::NoOrder { name: name.into() });
    }
    Ok(method)
}

/// CLI names of every method of [`registry`] (the embedded pairs are in [`pair_names`]).
pub fn method_names() -> Vec<&'static str> {
    registry().iter().map(|m| m.info().name).collect()
}

/// The method with this CLI name.
pub fn by_name(name: &str) -> Result<Box<dyn Integrator>, IntegratorError> {
    by_name_configured(name, &MethodSettings::default())
}
