use crate::{
    BackwardEuler, Bdf2, ExplicitRk, ImplicitMidpoint, Integrator, IntegratorError,
    LinearizedBackwardEuler, SymplecticEuler, VelocityVerlet,
};

/// Every method, in the order they are listed: explicit, symplectic, then implicit.
/// A new method appears in the CLI by being added here.
pub fn registry() -> Vec<Box<dyn Integrator>> {
    vec![
        Box::new(ExplicitRk::forward_euler()),
        Box::new(SymplecticEuler),
        Box::new(ExplicitRk::heun()),
        Box::new(ExplicitRk::midpoint()),
        Box::new(ExplicitRk::rk4()),
        Box::new(VelocityVerlet),
        Box::new(BackwardEuler::default()),
        Box::new(LinearizedBackwardEuler::default()),
        Box::new(ImplicitMidpoint::default()),
        Box::new(Bdf2::default()),
    ]
}

/// CLI names of every method.
pub fn method_names() -> Vec<&'static str> {
    registry().iter().map(|m| m.info().name).collect()
}

/// The method with this CLI name.
pub fn by_name(name: &str) -> Result<Box<dyn Integrator>, IntegratorError> {
    registry()
        .into_iter()
        .find(|m| m.info().name == name)
        .ok_or_else(|| IntegratorError::UnknownMethod {
            name: name.into(),
            valid: method_names().join(", "),
        })
}
