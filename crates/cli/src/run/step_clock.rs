//! The time after step n of a fixed-dt run, computed from n, never summed: `t0 + n / r` when
//! dt is the reciprocal of a whole rate r (0.05 = 1/20, 1/60: then t is the correctly rounded
//! n/r, so step 19 at 0.05 s is 0.95 s, not the sum 0.9500000000000013), else `t0 + n dt`;
//! the last planned step is at t_end exactly. What `run` prints and writes as a time.
use timestep_integrators::step_count;

/// Times of the steps of one fixed-dt run.
#[derive(Debug, Clone, Copy)]
pub struct StepClock {
    t0: f64,
    dt: f64,
    /// The whole rate 1/dt, when dt is exactly its reciprocal.
    rate: Option<f64>,
    t_end: f64,
    planned: usize,
}

impl StepClock {
    /// The clock of a run from `t0` to `t_end` with step `dt`.
    pub fn new(t0: f64, dt: f64, t_end: f64) -> Self {
        let r = (1.0 / dt).round();
        let rate =
            (r >= 1.0 && r < 2f64.powi(53) && (1.0 / r).to_bits() == dt.to_bits()).then_some(r);
        StepClock {
            t0,
            dt,
            rate,
            t_end,
            planned: step_count(t_end - t0, dt),
        }
    }

    /// The time after step `n` (s).
    pub fn time(&self, n: usize) -> f64 {
        if n >= self.planned {
            return self.t_end;
        }
        let elapsed = match self.rate {
            Some(r) => n as f64 / r,
            None => n as f64 * self.dt,
        };
        self.t0 + elapsed
    }
}

#[cfg(test)]
mod tests {
    use super::StepClock;

    #[test]
    fn times_are_computed_from_the_step_number() {
        let clock = StepClock::new(0.0, 0.05, 1.0);
        assert_eq!(clock.time(19), 0.95);
        assert_eq!(clock.time(20), 1.0);
        let sixtieth = StepClock::new(0.0, 1.0 / 60.0, 2.0);
        assert_eq!(sixtieth.time(57), 0.95);
        assert_eq!(sixtieth.time(60), 1.0);
        // 0.3 is no whole rate's reciprocal: n dt.
        let tenths = StepClock::new(1.0, 0.3, 10.0);
        assert_eq!(tenths.time(3), 1.0 + 3.0 * 0.3);
        assert_eq!(tenths.time(30), 10.0);
    }
}
