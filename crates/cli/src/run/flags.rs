//! The flags of `timestep run` that take a value, each checked once, at parse time: a clap
//! value parser per kind of value, so a bad value is refused before any work with the message
//! naming its flag; and the choices that map into the methods' settings.
use clap::builder::TypedValueParser;
use clap::error::ErrorKind;
use timestep_integrators::{
    Acceleration, ConstraintOrder, IntegratorError, LinearSolverChoice, TangentMode, Tolerances,
};

/// Check a positive finite number given on the command line.
pub fn positive(flag: &str, value: f64) -> anyhow::Result<f64> {
    check_positive(flag, value).map_err(anyhow::Error::msg)
}

/// The message for a number of seconds that is not positive and finite.
fn check_positive(flag: &str, value: f64) -> Result<f64, String> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(format!(
            "{flag} must be a positive finite number of seconds, got {value}"
        ))
    }
}

/// What a parsed value must also be, with the message (naming the flag) when it is not.
#[derive(Clone, Copy, Debug)]
pub enum Check {
    /// A positive finite number of seconds (`--dt`, `--t-end`).
    Seconds(&'static str),
    /// A positive finite rate (`--fps`: frames per second).
    Rate(&'static str),
    /// A relative tolerance (`--rtol`).
    Rtol,
    /// An absolute tolerance (`--atol`).
    Atol,
    /// XPBD's tether slack (`--tethers`: finite, >= 1).
    TetherSlack,
}

impl Check {
    /// `value` if it passes, else the message.
    fn check(self, value: f64) -> Result<f64, String> {
        match self {
            Check::Seconds(flag) => check_positive(flag, value),
            Check::Rate(_) if value.is_finite() && value > 0.0 => Ok(value),
            Check::Rate(flag) => Err(format!(
                "{flag} must be a positive finite number of frames per second, got {value}"
            )),
            Check::Rtol => Tolerances::new(value, 1.0)
                .map(|_| value)
                .map_err(|e| format!("--rtol: {e}")),
            Check::Atol => Tolerances::new(1.0, value)
                .map(|_| value)
                .map_err(|e| format!("--atol: {e}")),
            Check::TetherSlack if value.is_finite() && value >= 1.0 => Ok(value),
            Check::TetherSlack => Err(format!(
                "--tethers: {}",
                IntegratorError::BadTetherSlack { slack: value }
            )),
        }
    }
}

/// A number parsed as clap parses an `f64` (same message for text that is no number; a
/// number of seconds may also be a fraction `a/b`, [`crate::seconds`]), then checked: the message of a failed check is the whole `error:` line.
#[derive(Clone, Copy, Debug)]
pub struct Checked(pub Check);

impl TypedValueParser for Checked {
    type Value = f64;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<f64, clap::Error> {
        let number = match self.0 {
            Check::Seconds(flag) => crate::seconds::Seconds(flag).parse_ref(cmd, arg, value)?,
            Check::Rate(flag) => {
                crate::seconds::PerSecond(flag, "frames per second").parse_ref(cmd, arg, value)?
            }
            _ => {
                let parse: fn(&str) -> Result<f64, std::num::ParseFloatError> = str::parse;
                parse.parse_ref(cmd, arg, value)?
            }
        };
        self.0
            .check(number)
            .map_err(|m| clap::Error::raw(ErrorKind::ValueValidation, m).with_cmd(cmd))
    }
}

/// The `--linear-solver` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum LinearSolverArg {
    /// Full Newton: a fresh factorization at every Newton iteration (for comparison).
    FullNewton,
    /// Modified Newton: one f64 factorization per step, refreshed when convergence is poor.
    Direct,
    /// Modified Newton with an f32 factorization refined in f64 to the same residual.
    Mixed,
    /// Modified Newton with the factorization also kept across steps.
    Lagged,
}

impl From<LinearSolverArg> for LinearSolverChoice {
    fn from(l: LinearSolverArg) -> Self {
        match l {
            LinearSolverArg::FullNewton => LinearSolverChoice::FullNewton,
            LinearSolverArg::Direct => LinearSolverChoice::Direct,
            LinearSolverArg::Mixed => LinearSolverChoice::Mixed,
            LinearSolverArg::Lagged => LinearSolverChoice::Lagged,
        }
    }
}

/// The `--tangent` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Tangent {
    /// The exact dF/dx, dF/dv (LU with spring damping).
    Exact,
    /// Its symmetric part (Cholesky).
    Symmetric,
    /// Negative-semidefinite approximation (always Cholesky).
    Definite,
}

impl From<Tangent> for TangentMode {
    fn from(t: Tangent) -> Self {
        match t {
            Tangent::Exact => TangentMode::Exact,
            Tangent::Symmetric => TangentMode::Symmetric,
            Tangent::Definite => TangentMode::Definite,
        }
    }
}

/// The `--accelerate` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum AccelerateArg {
    /// Plain local/global iterations.
    None,
    /// Chebyshev semi-iteration (Wang 2015).
    Chebyshev,
    /// L-BFGS with the global matrix as initial Hessian (Liu, Bouaziz, Kavan 2017).
    Lbfgs,
}

impl From<AccelerateArg> for Acceleration {
    fn from(a: AccelerateArg) -> Self {
        match a {
            AccelerateArg::None => Acceleration::None,
            AccelerateArg::Chebyshev => Acceleration::Chebyshev,
            AccelerateArg::Lbfgs => Acceleration::Lbfgs,
        }
    }
}

/// The `--order` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum OrderArg {
    /// The scene's order.
    Scene,
    /// Greedy colours, each in scene order.
    Coloured,
}

impl From<OrderArg> for ConstraintOrder {
    fn from(o: OrderArg) -> Self {
        match o {
            OrderArg::Scene => ConstraintOrder::Scene,
            OrderArg::Coloured => ConstraintOrder::Coloured,
        }
    }
}
