//! The short measured step cost: a few steps of the method on the scene itself, one at a time.
use std::time::Instant;
use timestep_integrators::{Integrator, StepError};
use timestep_scenes::Scene;

/// Why a cost could not be measured (the candidate is then unstable at that dt).
#[derive(Debug, Clone, PartialEq)]
pub enum CostFailure {
    /// A step failed for good (an implicit solve that did not converge after its retries).
    Step(String),
    /// The state became non-finite within the measured steps.
    NonFinite,
}

/// Median wall time (s) of one step of `method` at `dt` on `scene`, from its initial state:
/// `warmup` untimed steps, then `timed` steps each timed on its own (set-up not timed).
/// Median, not mean: a step interrupted by another process does not move it.
pub fn step_cost(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    warmup: usize,
    timed: usize,
) -> Result<Result<f64, CostFailure>, timestep_integrators::IntegratorError> {
    let system = &scene.system;
    let mut stepper = method.init(system)?;
    let mut state = scene.initial.clone();
    let failed = |e: StepError| CostFailure::Step(e.to_string());
    for _ in 0..warmup {
        if let Err(e) = stepper.step(system, &mut state, dt) {
            return Ok(Err(failed(e)));
        }
    }
    let mut times = Vec::with_capacity(timed);
    for _ in 0..timed {
        let start = Instant::now();
        let result = stepper.step(system, &mut state, dt);
        times.push(start.elapsed().as_secs_f64());
        if let Err(e) = result {
            return Ok(Err(failed(e)));
        }
    }
    if !state.is_finite() {
        return Ok(Err(CostFailure::NonFinite));
    }
    Ok(Ok(median(&mut times)))
}

/// Median of a non-empty slice (mean of the middle two for even lengths).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_ignores_one_interrupted_step() {
        assert_eq!(median(&mut [1.0, 100.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }
}
