/// Consecutive accepted steps with `h |lambda|` above the limit before the run is called
/// stiff (15 in `dopri5.f`); 6 steps below it reset the count.
pub const STIFF_STEPS_TO_REPORT: usize = 15;

/// Steps below the limit that reset the count (6 in `dopri5.f`).
const NON_STIFF_STEPS_TO_RESET: usize = 6;

/// The stiffness found in a run: the step was held by stability, not accuracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessReport {
    /// Time at the end of the step that completed the stretch (s).
    pub t: f64,
    /// That step's size (s).
    pub dt: f64,
    /// Its estimate of `h |lambda|` (dimensionless).
    pub h_lambda: f64,
    /// The pair's limit on `h |lambda|`.
    pub limit: f64,
    /// Estimated stiffest frequency `|lambda|` (rad/s): the smallest `h |lambda| / h` over
    /// the stretch (the estimate errs high when the stage difference is not along the mode).
    pub frequency: f64,
    /// Consecutive accepted steps above the limit.
    pub steps: usize,
}

impl std::fmt::Display for StiffnessReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "stiffness detected at t = {:.6} s: for {} accepted steps the step was held by stability, not accuracy (h |lambda| = {:.3} > {}, dt = {:.4e} s); stiffest frequency |lambda| ~ {:.4e} rad/s",
            self.t,
            self.steps,
            self.h_lambda,
            self.limit,
            self.dt,
            self.frequency,
        )
    }
}

/// Hairer's stiffness test over a run (HW II, IV.2; `dopri5.f`): stiff when `h |lambda|`
/// exceeds the limit for [`STIFF_STEPS_TO_REPORT`] accepted steps in a row; reported once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessDetector {
    limit: f64,
    stiff_in_a_row: usize,
    non_stiff_in_a_row: usize,
    stretch_min_frequency: f64,
    reported: bool,
}

impl StiffnessDetector {
    /// A detector for a pair whose limit on `h |lambda|` is `limit`.
    pub fn new(limit: f64) -> Self {
        Self {
            limit,
            stiff_in_a_row: 0,
            non_stiff_in_a_row: 0,
            stretch_min_frequency: f64::INFINITY,
            reported: false,
        }
    }

    /// Record an accepted step of size `dt` ending at `t` with estimate `h_lambda`; the report,
    /// the first time the stretch is long enough.
    pub fn observe(&mut self, h_lambda: f64, t: f64, dt: f64) -> Option<StiffnessReport> {
        if h_lambda > self.limit {
            self.non_stiff_in_a_row = 0;
            if self.stiff_in_a_row == 0 {
                self.stretch_min_frequency = f64::INFINITY;
            }
            self.stiff_in_a_row += 1;
            self.stretch_min_frequency = self.stretch_min_frequency.min(h_lambda / dt);
            if self.stiff_in_a_row >= STIFF_STEPS_TO_REPORT && !self.reported {
                self.reported = true;
                return Some(StiffnessReport {
                    t,
                    dt,
                    h_lambda,
                    limit: self.limit,
                    frequency: self.stretch_min_frequency,
                    steps: self.stiff_in_a_row,
                });
            }
        } else {
            self.non_stiff_in_a_row += 1;
            if self.non_stiff_in_a_row >= NON_STIFF_STEPS_TO_RESET {
                self.stiff_in_a_row = 0;
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_once_after_a_sustained_stretch_and_forgives_short_ones() {
        let mut d = StiffnessDetector::new(3.25);
        // 14 stiff steps, then 6 calm ones: the count resets.
        for _ in 0..14 {
            assert!(d.observe(3.3, 1.0, 0.01).is_none());
        }
        for _ in 0..6 {
            assert!(d.observe(1.0, 1.0, 0.01).is_none());
        }
        for _ in 0..14 {
            assert!(d.observe(3.3, 1.0, 0.01).is_none());
        }
        let r = d.observe(3.3, 2.0, 0.01).expect("15 in a row");
        assert_eq!(r.steps, 15);
        assert!((r.frequency - 330.0).abs() < 1e-9);
        assert!(d.observe(3.3, 2.0, 0.01).is_none(), "reported once");
    }
}
