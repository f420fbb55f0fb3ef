//! Work bounds of a run, checked in the stepping loop: the steps a fixed dt plans, the step
//! attempts an error-controlled run may take, and the smallest step that still advances time.
use crate::StepError;

/// Default most steps of one run: 1e9, more than any standard scene needs at its smallest
/// sensible dt (cloth-128 at 1e-6 s for 1 s is 1e6 steps), and few enough to refuse a typo.
pub const DEFAULT_MAX_STEPS: usize = 1_000_000_000;

/// Steps to cover `duration` with step `dt`, as a float (an absurd request counts without
/// overflow): `ceil(duration / dt - 1e-9)`, at least 0 (also for a NaN quotient). The one
/// formula of every step count and work bound.
pub fn steps_to_cover(duration: f64, dt: f64) -> f64 {
    (duration / dt - 1e-9).ceil().max(0.0)
}

/// Number of steps to reach `duration` with step `dt`: [`steps_to_cover`] as a count.
pub fn step_count(duration: f64, dt: f64) -> usize {
    steps_to_cover(duration, dt) as usize
}

/// The steps of a run from `t_start` to `t_end` with step `dt`, checked before any work:
/// dt must be positive and finite and advance time (`t + dt != t`) at both ends, and the
/// count `ceil((t_end - t_start) / dt - 1e-9)` must not exceed `max_steps`.
pub fn planned_steps(
    t_start: f64,
    t_end: f64,
    dt: f64,
    max_steps: usize,
) -> Result<usize, StepError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::InvalidDt { dt, at_time: None });
    }
    if t_end.is_nan() || t_end <= t_start {
        return Ok(0);
    }
    // Spacing of f64 grows with |t|: if dt advances the larger end, it advances every time
    // in between. (Checked at both ends for negative start times.)
    for t in [t_start, t_end] {
        if t.is_finite() && t + dt == t {
            return Err(StepError::InvalidDt {
                dt,
                at_time: Some(t),
            });
        }
    }
    let steps = steps_to_cover(t_end - t_start, dt);
    if steps.is_nan() || steps > max_steps as f64 {
        return Err(StepError::TooManySteps {
            steps,
            limit: max_steps,
            dt,
            t_start,
            t_end,
        });
    }
    Ok(steps as usize)
}

/// The step attempts of an error-controlled run, accepted and rejected, against its bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct StepBudget {
    /// Most attempts.
    pub max_steps: usize,
    /// Attempts so far.
    pub attempts: usize,
}

impl StepBudget {
    /// Take one attempt of step `dt` at `t`: refused once the budget is spent, or when `dt`
    /// is below `dt_floor` (at least 16 ulp of `t`, so that `t + dt` still advances; NaN fails).
    pub fn attempt(&mut self, t: f64, dt: f64, dt_floor: f64) -> Result<(), StepError> {
        let floor = dt_floor.max(16.0 * f64::EPSILON * t.abs());
        if dt.is_nan() || dt < floor {
            return Err(StepError::StepSizeTooSmall { t, dt, floor });
        }
        if self.attempts >= self.max_steps {
            return Err(StepError::StepBudgetExhausted {
                t,
                dt,
                attempts: self.attempts,
            });
        }
        self.attempts += 1;
        Ok(())
    }
}
