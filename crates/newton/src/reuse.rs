//! When the Newton solver keeps a factorization of the Jacobian and when it refreshes it
//! (modified Newton, lagged factorizations). Rules and constants: `docs/newton.md`, modelled on
//! CVODE (Hindmarsh et al., ACM TOMS 31(3), 2005; CVODE user guide, "Mathematical
//! considerations").

/// How the Newton solver reuses a factorization of the Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum JacobianReuse {
    /// Full Newton: a fresh Jacobian and factorization at every iteration.
    #[default]
    Never,
    /// Modified Newton: the first iteration of each solve factorizes; later iterations reuse
    /// that factorization until the refresh rule asks for a new one.
    WithinSolve,
    /// Lagged: like `WithinSolve`, but the factorization is also kept from one solve to the
    /// next, up to [`MAX_FACTORIZATION_AGE`] solves.
    AcrossSolves,
}

/// Refresh when an iteration's residual contraction `|r_k| / |r_{k-1}|` exceeds this (CVODE's
/// convergence-rate constant `CRDOWN = 0.3`, used here as the threshold on the rate itself).
pub const MAX_CONTRACTION_RATE: f64 = 0.3;

/// A held factorization serves at most this many solves (CVODE's `MSBP = 20`, the maximum
/// number of steps between linear-solver set-ups).
pub const MAX_FACTORIZATION_AGE: usize = 20;

/// The factorization the solver currently holds and what the rule has decided about it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct HeldFactorization {
    /// A factorization of some Jacobian of this problem is held by the linear solver.
    valid: bool,
    /// The rule asked for a refresh before the next use.
    stale: bool,
    /// Solves started since the held factorization was computed (0 during its own solve).
    age: usize,
}

impl HeldFactorization {
    /// At the start of a solve: keep the factorization only for [`JacobianReuse::AcrossSolves`],
    /// and only while it is younger than [`MAX_FACTORIZATION_AGE`] solves.
    pub(crate) fn begin_solve(&mut self, reuse: JacobianReuse) {
        if reuse != JacobianReuse::AcrossSolves {
            self.valid = false;
            return;
        }
        if self.valid {
            self.age += 1;
            if self.age >= MAX_FACTORIZATION_AGE {
                self.stale = true;
            }
        }
    }

    /// True when this iteration must factorize a fresh Jacobian.
    pub(crate) fn needs_factorization(&self, reuse: JacobianReuse) -> bool {
        reuse == JacobianReuse::Never || !self.valid || self.stale
    }

    /// True when a factorization now would replace one held for reuse (a refresh).
    pub(crate) fn is_refresh(&self, reuse: JacobianReuse) -> bool {
        reuse != JacobianReuse::Never && self.valid
    }

    /// A fresh factorization succeeded.
    pub(crate) fn factorized(&mut self) {
        *self = Self {
            valid: true,
            stale: false,
            age: 0,
        };
    }

    /// Forget the factorization (a failed factorization or solve leaves nothing reusable).
    pub(crate) fn discard(&mut self) {
        self.valid = false;
    }

    /// Ask for a refresh before the next use.
    pub(crate) fn refresh(&mut self) {
        self.stale = true;
    }

    /// After an accepted iteration with contraction `rate` and `cuts` line-search halvings:
    /// refresh when the rate is poor or the step needed damping (the factor was taken far from
    /// where it is used).
    pub(crate) fn after_iteration(&mut self, rate: f64, cuts: usize) {
        // NaN (a non-finite rate) counts as poor.
        let good = rate <= MAX_CONTRACTION_RATE;
        if !good || cuts > 0 {
            self.stale = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_newton_always_factorizes_and_never_counts_refreshes() {
        let mut h = HeldFactorization::default();
        h.begin_solve(JacobianReuse::Never);
        h.factorized();
        assert!(h.needs_factorization(JacobianReuse::Never));
        assert!(!h.is_refresh(JacobianReuse::Never));
    }

    #[test]
    fn modified_newton_drops_the_factor_between_solves_and_lagged_keeps_it_until_its_age() {
        let mut h = HeldFactorization::default();
        h.factorized();
        h.begin_solve(JacobianReuse::WithinSolve);
        assert!(h.needs_factorization(JacobianReuse::WithinSolve));
        assert!(!h.is_refresh(JacobianReuse::WithinSolve));

        let lagged = JacobianReuse::AcrossSolves;
        h.factorized();
        for _ in 1..MAX_FACTORIZATION_AGE {
            h.begin_solve(lagged);
            assert!(!h.needs_factorization(lagged));
        }
        h.begin_solve(lagged);
        assert!(h.needs_factorization(lagged) && h.is_refresh(lagged));
    }

    #[test]
    fn a_poor_rate_a_damped_step_or_nan_asks_for_a_refresh() {
        let reuse = JacobianReuse::WithinSolve;
        for (rate, cuts, stale) in [
            (0.1, 0, false),
            (MAX_CONTRACTION_RATE, 0, false),
            (0.31, 0, true),
            (0.01, 1, true),
            (f64::NAN, 0, true),
        ] {
            let mut h = HeldFactorization::default();
            h.factorized();
            h.after_iteration(rate, cuts);
            assert_eq!(
                h.needs_factorization(reuse),
                stale,
                "rate {rate} cuts {cuts}"
            );
        }
    }
}
