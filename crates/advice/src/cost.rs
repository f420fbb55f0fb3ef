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

/// A measured step cost and how much its samples spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCost {
    /// Least wall time per step (s) over the samples: the calibrated cost. A load can only
    /// add time to a batch, so the least-interrupted batch is the most repeatable figure.
    pub seconds: f64,
    /// Median over the samples of the wall time per step (s).
    pub median: f64,
    /// Newton iterations per step over the timed samples (0 without Newton).
    pub newton_per_step: f64,
    /// Spread of the samples' time per step over their median, the lowest and highest sample
    /// left out from 4 samples on (0 for one sample): the noise a comparison of two costs
    /// must clear.
    pub noise: f64,
}

/// How a step cost is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostSampling {
    /// Untimed steps first (first-step work, BDF2's start-up).
    pub warmup_steps: usize,
    /// Timed samples; their median is the cost (at least one is taken).
    pub samples: usize,
    /// A sample runs steps until it has lasted this long (s), at least one step.
    pub min_sample_seconds: f64,
    /// Sampling stops early once the samples together have lasted this long (s).
    pub budget_seconds: f64,
}

/// Wall time (s) per step of `method` at `dt` on `scene`, from its initial state: the least
/// over samples, each a batch of steps lasting at least `min_sample_seconds` (set-up not
/// timed), beside the median. A batch, not a single step: on a loaded machine a 50 µs step
/// is rarely interrupted while a 10 ms one is, so single steps would favour cheap steps over
/// what a whole run costs; the minimum keeps interrupted batches from moving it.
pub fn step_cost(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    sampling: &CostSampling,
) -> Result<Result<StepCost, CostFailure>, timestep_integrators::IntegratorError> {
    let system = &scene.system;
    let mut stepper = method.init(system)?;
    let mut state = scene.initial.clone();
    let failed = |e: StepError| CostFailure::Step(e.to_string());
    for _ in 0..sampling.warmup_steps {
        if let Err(e) = stepper.step(system, &mut state, dt) {
            return Ok(Err(failed(e)));
        }
    }
    let mut per_step = Vec::with_capacity(sampling.samples.max(1));
    let mut total = 0.0;
    let (newton_before, mut timed_steps) = (stepper.stats().newton_iterations, 0usize);
    while per_step.len() < sampling.samples.max(1) {
        let start = Instant::now();
        let mut steps = 0usize;
        let seconds = loop {
            if let Err(e) = stepper.step(system, &mut state, dt) {
                return Ok(Err(failed(e)));
            }
            steps += 1;
            let seconds = start.elapsed().as_secs_f64();
            if seconds >= sampling.min_sample_seconds {
                break seconds;
            }
        };
        if !state.is_finite() {
            return Ok(Err(CostFailure::NonFinite));
        }
        per_step.push(seconds / steps as f64);
        timed_steps += steps;
        total += seconds;
        if total >= sampling.budget_seconds {
            break;
        }
    }
    let mut cost = summarise(&mut per_step);
    let newton = stepper.stats().newton_iterations - newton_before;
    cost.newton_per_step = newton as f64 / timed_steps.max(1) as f64;
    Ok(Ok(cost))
}

/// The least of non-empty `samples`, their median and their spread over it: second-highest
/// minus second-lowest from 4 samples on (highest minus lowest below), so one interrupted
/// batch does not widen it.
pub(crate) fn summarise(samples: &mut [f64]) -> StepCost {
    let middle = median(samples);
    // Sorted by `median`.
    let n = samples.len();
    let cut = usize::from(n >= 4);
    let spread = samples[n - 1 - cut] - samples[cut];
    let noise = if middle > 0.0 { spread / middle } else { 0.0 };
    StepCost {
        seconds: samples[0],
        median: middle,
        newton_per_step: 0.0,
        noise,
    }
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
    use super::{median, summarise};

    #[test]
    fn median_ignores_one_interrupted_step() {
        assert_eq!(median(&mut [1.0, 100.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn the_noise_is_the_spread_without_the_extreme_samples() {
        let cost = summarise(&mut [2.0, 100.0, 2.2, 1.8, 0.5]);
        assert_eq!((cost.seconds, cost.median), (0.5, 2.0));
        assert!((cost.noise - 0.2).abs() < 1e-12, "{cost:?}");
        // Three samples: the whole range.
        let cost = summarise(&mut [1.0, 3.0, 2.0]);
        assert_eq!((cost.median, cost.noise), (2.0, 1.0));
        assert_eq!(summarise(&mut [4.0]).noise, 0.0);
    }
}
