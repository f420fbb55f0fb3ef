//! Levenberg-Marquardt shift of an indefinite Hessian: factorize `H + mu D` (`D` a positive
//! diagonal metric, the mass matrix for the implicit steps) instead of `H` when Newton minimizes
//! a merit whose gradient is the residual. Rule and constants: `docs/newton.md`, "Levenberg-
//! Marquardt shift"; sources: Nocedal & Wright, "Numerical Optimization" (2nd ed., 2006),
//! sec. 3.4 (modified Newton with a multiple of the identity added until the matrix is positive
//! definite, Algorithm 3.3) and ch. 4 / sec. 10.3 (the Levenberg-Marquardt parameter of a trust
//! region, raised after a poor step and lowered after a good one).

/// Smallest first nonzero shift, relative to the metric `D` (a fresh `mu` after `mu = 0` is
/// `max(SHIFT_INITIAL, 2 max_i(-J_ii / D_i))`: enough to make every diagonal entry positive,
/// Nocedal & Wright's Algorithm 3.3 start `-min_i a_ii + beta`, in the metric's units).
pub const SHIFT_INITIAL: f64 = 1.0;

/// Factor by which `mu` grows when the shifted direction is not a descent direction of the
/// merit (the shifted matrix is still indefinite along it) or the line search cut the step
/// (Nocedal & Wright's Algorithm 3.3 doubles; 4 costs fewer refactorizations).
pub const SHIFT_RAISE: f64 = 4.0;

/// Factor by which `mu` shrinks after a full step (no line-search cut).
pub const SHIFT_LOWER: f64 = 0.25;

/// A shift below `SHIFT_MIN` after lowering becomes 0: plain Newton, so the iteration converges
/// quadratically where the Hessian is positive definite.
pub const SHIFT_MIN: f64 = 1e-3;

/// Largest shift: at `mu = SHIFT_MAX` the direction is taken whatever its slope (the unshifted
/// fallback of the line search then applies).
pub const SHIFT_MAX: f64 = 1e8;

/// The current shift `mu` of a Newton solver and the rule that moves it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct HessianShift {
    /// Current `mu` (>= 0), kept from one solve to the next.
    pub(crate) mu: f64,
}

impl HessianShift {
    /// Raise `mu` (a direction that is not a descent direction, or a cut step); from 0 to
    /// `max(SHIFT_INITIAL, 2 negative)` with `negative = max_i(-J_ii / D_i)`. Returns false
    /// when `mu` is already at [`SHIFT_MAX`].
    pub(crate) fn raise(&mut self, negative: f64) -> bool {
        if self.mu >= SHIFT_MAX {
            return false;
        }
        let start = SHIFT_INITIAL.max(2.0 * negative);
        self.mu = if self.mu == 0.0 {
            start
        } else {
            self.mu * SHIFT_RAISE
        }
        .min(SHIFT_MAX);
        true
    }

    /// Lower `mu` after a full step; below [`SHIFT_MIN`] it becomes 0.
    pub(crate) fn lower(&mut self) {
        self.mu *= SHIFT_LOWER;
        if self.mu < SHIFT_MIN {
            self.mu = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raise_starts_at_the_initial_shift_and_stops_at_the_maximum() {
        let mut s = HessianShift::default();
        assert!(s.raise(0.0));
        assert_eq!(s.mu, SHIFT_INITIAL);
        assert!(s.raise(0.0));
        assert_eq!(s.mu, SHIFT_INITIAL * SHIFT_RAISE);
        s.mu = SHIFT_MAX;
        assert!(!s.raise(0.0));
        assert_eq!(s.mu, SHIFT_MAX);
        // A negative diagonal sets the start: J_ii = -3 D_i needs mu > 3.
        let mut s = HessianShift::default();
        assert!(s.raise(3.0));
        assert_eq!(s.mu, 6.0);
    }

    #[test]
    fn lower_reaches_plain_newton() {
        let mut s = HessianShift { mu: SHIFT_INITIAL };
        let mut steps = 0;
        while s.mu > 0.0 {
            s.lower();
            steps += 1;
        }
        // 1 -> 0.25 -> ... -> 0.25^4 = 0.0039 -> 0 (below SHIFT_MIN = 1e-3).
        assert_eq!(steps, 5);
    }
}
