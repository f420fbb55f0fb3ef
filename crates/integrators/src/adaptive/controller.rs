use crate::{ExplicitRk, IntegratorError};

/// Error tolerances of an error-controlled run: component `i` of the error estimate is
/// measured against `atol + rtol max(|y0_i|, |y1_i|)`, over positions (m) and velocities (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    rtol: f64,
    atol: f64,
}

impl Tolerances {
    /// Checked tolerances: `rtol` finite and `> 0`, `atol` finite and `>= 0`.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, IntegratorError> {
        if !(rtol.is_finite() && rtol > 0.0) {
            return Err(IntegratorError::InvalidTolerance {
                name: "rtol",
                value: rtol,
                requirement: "> 0",
            });
        }
        if !(atol.is_finite() && atol >= 0.0) {
            return Err(IntegratorError::InvalidTolerance {
                name: "atol",
                value: atol,
                requirement: ">= 0",
            });
        }
        Ok(Self { rtol, atol })
    }

    /// Relative tolerance (dimensionless).
    pub fn rtol(&self) -> f64 {
        self.rtol
    }

    /// Absolute tolerance (m for positions, m/s for velocities).
    pub fn atol(&self) -> f64 {
        self.atol
    }
}

/// A PI step-size controller (Gustafsson 1991, BIT 31; HW II, IV.2, (2.43c)):
/// after an accepted step `h_new = h * clamp(safety * err^-beta1 * err_prev^beta2, fac_min,
/// fac_max)`, with no growth right after a rejection; after a rejection
/// `h_new = h * max(fac_min, safety * err^-beta1)` (the I part only, as `dopri5.f`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiController {
    /// Exponent on the current error (for DOPRI5 `1/5 - 0.75 beta2 = 0.17`).
    pub beta1: f64,
    /// Exponent on the previous accepted error (for DOPRI5 0.04).
    pub beta2: f64,
    /// Safety factor on the predicted step (0.9).
    pub safety: f64,
    /// Smallest factor of one step change (0.2).
    pub fac_min: f64,
    /// Largest factor of one step change (10).
    pub fac_max: f64,
    err_prev: f64,
    rejected_last: bool,
}

impl PiController {
    /// A controller with exponents `beta1`, `beta2`, safety 0.9 and growth limits 0.2 ... 10
    /// (HW II, IV.2 and `dopri5.f`: `fac1 = 0.2`, `fac2 = 10`, `safe = 0.9`).
    pub fn new(beta1: f64, beta2: f64) -> Self {
        Self {
            beta1,
            beta2,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            // dopri5.f starts with facold = 1e-4.
            err_prev: 1e-4,
            rejected_last: false,
        }
    }

    /// The usual exponents for `method`, Hairer's for every pair: `beta2 = 0.04`,
    /// `beta1 = 1/k - 0.75 beta2` with `k = q + 1` the order of the error estimate
    /// (HW II, IV.2, p. 28-29; `BETA` and `EXPO1` of `dopri5.f`): 0.17 for the 5(4) pairs,
    /// 0.303 for bs3. At a steady step the accepted error settles at
    /// `0.9^(1 / (beta1 - beta2)) = 0.44` (5(4)) of the tolerance.
    pub fn for_method(method: &ExplicitRk) -> Self {
        let k = method
            .tableau
            .embedded
            .as_ref()
            .map_or(method.tableau.order, |e| e.order + 1);
        let beta2 = 0.04;
        Self::new(1.0 / f64::from(k) - 0.75 * beta2, beta2)
    }

    /// Forget the previous error (a fresh start).
    pub fn reset(&mut self) {
        self.err_prev = 1e-4;
        self.rejected_last = false;
    }

    /// The next step after a step of size `h` accepted with error norm `err <= 1`.
    pub fn accept(&mut self, err: f64, h: f64) -> f64 {
        let raw = self.safety * err.powf(-self.beta1) * self.err_prev.powf(self.beta2);
        let mut fac = raw.clamp(self.fac_min, self.fac_max);
        if !fac.is_finite() {
            fac = self.fac_max;
        }
        if self.rejected_last {
            fac = fac.min(1.0);
        }
        self.err_prev = err.max(1e-4);
        self.rejected_last = false;
        h * fac
    }

    /// The retry after a step of size `h` rejected with error norm `err > 1` (or NaN: a
    /// non-finite trial, cut by `fac_min`).
    pub fn reject(&mut self, err: f64, h: f64) -> f64 {
        self.rejected_last = true;
        let fac = self.safety * err.powf(-self.beta1);
        if fac.is_nan() {
            return h * self.fac_min;
        }
        h * fac.clamp(self.fac_min, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances_refuse_out_of_range_values() {
        for (r, a) in [
            (0.0, 1e-9),
            (-1e-6, 1e-9),
            (f64::NAN, 1e-9),
            (1e-6, -1e-9),
            (1e-6, f64::NAN),
            (f64::INFINITY, 0.0),
        ] {
            assert!(Tolerances::new(r, a).is_err(), "rtol {r}, atol {a}");
        }
        assert!(Tolerances::new(1e-6, 0.0).is_ok());
    }

    #[test]
    fn controller_grows_within_limits_and_not_after_a_rejection() {
        let mut c = PiController::new(0.17, 0.04);
        // err = 1 after a history of err = 1: factor = safety.
        c.accept(1.0, 1.0);
        assert!((c.accept(1.0, 1.0) - 0.9).abs() < 1e-15);
        // Tiny error: growth capped at fac_max.
        assert_eq!(c.accept(1e-30, 1.0), 10.0);
        // Huge error: cut capped at fac_min.
        assert_eq!(c.reject(1e30, 1.0), 0.2);
        // Right after a rejection, no growth even for a tiny error.
        assert_eq!(c.accept(1e-30, 1.0), 1.0);
        assert_eq!(c.reject(f64::NAN, 1.0), 0.2);
    }
}
