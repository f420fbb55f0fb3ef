//! Work bounds: every command counts the steps it is about to take before taking them,
//! and refuses more than `--max-steps` (default 1e9) or a dt that cannot advance time.
use anyhow::{anyhow, bail, Result};
use clap::Args;
use timestep_integrators::{planned_steps, readable_number, StepError, DEFAULT_MAX_STEPS};
use timestep_precision::PrecisionError;

/// The `--max-steps` flag, shared by the commands that step.
#[derive(Args, Debug, Clone, Copy)]
pub struct MaxSteps {
    /// Most steps the command may take (a run; a sweep, an advice or a report in all; a
    /// dt-limit search at most), checked before any work. A whole number, e.g. 1e10.
    #[arg(long = "max-steps", default_value_t = DEFAULT_MAX_STEPS, allow_hyphen_values = true,
        value_parser = crate::whole_number::WholeNumber("--max-steps"))]
    pub max_steps: usize,
}

/// The steps of one run from `t_start` to `t_end` with step `dt`, each of `iterations`
/// inner iterations (`--iterations` of xpbd and projective dynamics; `None`: one pass), or
/// the error naming the flag to change: `--dt` when dt cannot advance time, `--max-steps`
/// when the run is longer, or when its steps times its iterations, the product named, are
/// more than `--max-steps`.
pub fn run_steps(
    t_start: f64,
    t_end: f64,
    dt: f64,
    iterations: Option<usize>,
    max_steps: usize,
) -> Result<usize> {
    match planned_steps(t_start, t_end, dt, max_steps) {
        Ok(n) => match iterations {
            Some(k) if (n as f64) * (k as f64) > max_steps as f64 => bail!(
                "the run needs {n} steps x {k} iterations per step = {} step-iterations (dt = {} s to t_end = {} s), more than --max-steps {max_steps}; lower --iterations, use a larger --dt or raise --max-steps",
                readable_number(n as f64 * k as f64),
                readable_number(dt),
                readable_number(t_end)
            ),
            _ => Ok(n),
        },
        Err(e @ StepError::InvalidDt { .. }) => bail!("--dt: {e}"),
        Err(StepError::TooManySteps { steps, limit, .. }) => bail!(
            "the run needs {} steps (dt = {} s to t_end = {} s), more than --max-steps {limit}; raise --max-steps or use a larger --dt",
            readable_number(steps),
            readable_number(dt),
            readable_number(t_end)
        ),
        Err(e) => Err(e.into()),
    }
}

/// The error of work over `--max-steps` in the flag's words (what the work is, its most
/// steps, its largest part, then `lower` and `raise --max-steps`); other errors under
/// `context`.
pub fn refuse_work(e: PrecisionError, lower: &str, context: &str) -> anyhow::Error {
    match e {
        PrecisionError::TooManySteps {
            work,
            steps,
            limit,
            largest,
            largest_steps,
        } => anyhow!(
            "{work} may take up to {} steps, more than --max-steps {limit} (the most: {largest}, up to {} steps); {lower}raise --max-steps",
            readable_number(steps),
            readable_number(largest_steps)
        ),
        e => anyhow::Error::new(e).context(context.to_string()),
    }
}
