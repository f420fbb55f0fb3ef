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
    #[arg(long = "max-steps", default_value_t = DEFAULT_MAX_STEPS, value_parser = parse_max_steps)]
    pub max_steps: usize,
}

/// A step limit: a whole number >= 1, in plain or scientific notation (`1e10`).
fn parse_max_steps(s: &str) -> std::result::Result<usize, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("must be a whole number >= 1, got {s}"))?;
    if v.is_finite() && v >= 1.0 && v.fract() == 0.0 && v <= usize::MAX as f64 {
        Ok(v as usize)
    } else {
        Err(format!("must be a whole number >= 1, got {s}"))
    }
}

/// The steps of one run from `t_start` to `t_end` with step `dt`, or the error naming the
/// flag to change: `--dt` when dt cannot advance time, `--max-steps` when the run is longer.
pub fn run_steps(t_start: f64, t_end: f64, dt: f64, max_steps: usize) -> Result<usize> {
    match planned_steps(t_start, t_end, dt, max_steps) {
        Ok(n) => Ok(n),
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
