//! The method options in effect for a run, as the integrator reports them: one struct that
//! the JSON flattens into its top level (the fields `tangent`, `linear_solver`, `threads`,
//! `iterations`, `accelerate`, `tethers`, `order`) and the summary prints generically, so an option added here
//! shows in both.
use serde::Serialize;
use timestep_integrators::{
    Acceleration, ConstraintOrder, Integrator, LinearSolverChoice, TangentMode,
};

/// The options of the method that ran (each `None`, or absent, where it has no such option).
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct MethodOptions {
    /// The tangent of an implicit method (`exact`, `symmetric`, `definite`), else null.
    pub tangent: Option<&'static str>,
    /// The linear solver of a Newton method (`full-newton`, `direct`, `mixed`, `lagged`), else null.
    pub linear_solver: Option<&'static str>,
    /// Threads of an implicit method's factorizations, else null.
    pub threads: Option<usize>,
    /// Iterations per step of xpbd and projective-dynamics (absent for other methods).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
    /// Projective dynamics' acceleration (`none`, `chebyshev`, `lbfgs`; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerate: Option<&'static str>,
    /// XPBD's tether slack, null when tethers are off (and for every other method).
    pub tethers: Option<f64>,
    /// XPBD's constraint order (`scene`, `coloured`), null for every other method.
    pub order: Option<&'static str>,
}

impl MethodOptions {
    /// The options `integrator` runs with.
    pub fn of(integrator: &dyn Integrator) -> Self {
        MethodOptions {
            tangent: integrator.tangent().map(|t| match t {
                TangentMode::Exact => "exact",
                TangentMode::Symmetric => "symmetric",
                TangentMode::Definite => "definite",
            }),
            linear_solver: integrator.linear_solver().map(|l| match l {
                LinearSolverChoice::FullNewton => "full-newton",
                LinearSolverChoice::Direct => "direct",
                LinearSolverChoice::Mixed => "mixed",
                LinearSolverChoice::Lagged => "lagged",
            }),
            threads: integrator.threads(),
            iterations: integrator.iterations(),
            accelerate: integrator.acceleration().map(Acceleration::as_str),
            tethers: integrator.tethers(),
            order: integrator.constraint_order().map(ConstraintOrder::as_str),
        }
    }

    /// Every option in effect as `name value` pairs, by name (`linear-solver direct  tangent
    /// definite  threads 1`), or `None` for a method without options; read from the
    /// serialized fields, so a new field prints without a change here.
    pub fn summary(&self) -> Option<String> {
        let serde_json::Value::Object(fields) = serde_json::to_value(self).ok()? else {
            return None;
        };
        let pairs: Vec<String> = fields
            .iter()
            .filter_map(|(name, value)| {
                let text = match value {
                    serde_json::Value::Null => return None,
                    serde_json::Value::String(s) => s.clone(),
                    other => other.to_string(),
                };
                Some(format!("{} {text}", name.replace('_', "-")))
            })
            .collect();
        (!pairs.is_empty()).then(|| pairs.join("  "))
    }
}
