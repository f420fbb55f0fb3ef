//! The backtracking Armijo line search's parts: the sufficient-decrease test of an iteration
//! (on the problem's merit or on `0.5 |r|^2`, monotone or nonmonotone), the memory of recent
//! merits, and the step it accepts. The search loop itself is `NewtonSolver::line_search`.

use crate::newton::dot;
use crate::{NewtonOptions, NONMONOTONE_MAX_MEMORY};

/// Relative size below which a change of a custom merit is rounding noise (1e-12).
const MERIT_RESOLUTION: f64 = 1e-12;

/// The step an iteration accepted along its direction.
pub(crate) struct Step {
    /// Step length in `(0, 1]`.
    pub(crate) t: f64,
    /// Line-search halvings.
    pub(crate) cuts: usize,
    /// True when the line search used the problem's merit.
    pub(crate) use_custom: bool,
    /// The merit at the accepted trial (NaN when none was evaluated).
    pub(crate) trial_merit: f64,
}

impl Step {
    /// The full step of a reused factorization (no line search).
    pub(crate) const FULL: Step = Step {
        t: 1.0,
        cuts: 0,
        use_custom: false,
        trial_merit: f64::NAN,
    };
}

/// Default merits `0.5 |r|^2` of the latest Newton iterates, newest first, for the nonmonotone
/// search. The initial guess is not one of them: a rise up to its residual (the predictor's
/// error) would let the first, poorest linearizations wander.
pub(crate) struct RecentMerits {
    values: [f64; NONMONOTONE_MAX_MEMORY],
    len: usize,
    /// [`NewtonOptions::nonmonotone_memory`] clamped to `1..=NONMONOTONE_MAX_MEMORY`.
    memory: usize,
}

impl RecentMerits {
    /// No merits yet; `memory` as [`NewtonOptions::nonmonotone_memory`].
    pub(crate) fn new(memory: usize) -> Self {
        Self {
            values: [0.0; NONMONOTONE_MAX_MEMORY],
            len: 0,
            memory: memory.clamp(1, NONMONOTONE_MAX_MEMORY),
        }
    }

    /// The largest of `m0` and the last `memory` merits.
    pub(crate) fn max_with(&self, m0: f64) -> f64 {
        self.values[..self.len.min(self.memory)]
            .iter()
            .fold(m0, |a, &b| a.max(b))
    }

    /// Records the merit of a new iterate.
    pub(crate) fn push(&mut self, merit: f64) {
        self.values.copy_within(0..NONMONOTONE_MAX_MEMORY - 1, 1);
        self.values[0] = merit;
        self.len = (self.len + 1).min(NONMONOTONE_MAX_MEMORY);
    }
}

/// The sufficient-decrease test of one iteration's line search.
pub(crate) struct ArmijoTest {
    /// True when the test is on the problem's merit (else on `0.5 |r|^2`).
    custom: bool,
    /// The merit at the current iterate.
    m0: f64,
    /// The merit's slope `phi'(0)` along the direction.
    slope: f64,
    /// The merit a trial must fall below (plus the Armijo term): `m0`, or for `0.5 |r|^2` the
    /// largest of the last `memory` merits (GLL 1986; memory 1 gives `m0` itself).
    reference: f64,
    /// [`NewtonOptions::armijo_c1`].
    c1: f64,
    /// [`NewtonOptions::line_search`]; `false` accepts every finite trial.
    enabled: bool,
}

impl ArmijoTest {
    /// The test along `du` from the iterate with residual `r` (`res = |r|`), custom merit
    /// `custom_merit` and recent default merits `recent`.
    pub(crate) fn new(
        (custom_merit, recent): (Option<f64>, &RecentMerits),
        res: f64,
        (r, du): (&[f64], &[f64]),
        opts: &NewtonOptions,
    ) -> Self {
        let (custom, m0, slope) = armijo_slope(custom_merit, res, r, du);
        let reference = if custom { m0 } else { recent.max_with(m0) };
        Self {
            custom,
            m0,
            slope,
            reference,
            c1: opts.armijo_c1,
            enabled: opts.line_search,
        }
    }

    /// True when the test is on the problem's merit.
    pub(crate) fn uses_custom(&self) -> bool {
        self.custom
    }

    /// Whether the trial at step length `t` with merit `trial_merit` and residual `rt` is
    /// accepted (`res` the current residual).
    pub(crate) fn accepts(&self, trial_merit: f64, rt: f64, res: f64, t: f64) -> bool {
        // Near a root a custom merit's decrease sinks below its rounding
        // (|dphi| ~ |r|^2 against phi ~ 1): there a smaller residual decides.
        let unresolved = self.custom
            && trial_merit.is_finite()
            && (trial_merit - self.m0).abs() <= MERIT_RESOLUTION * self.m0.abs()
            && rt < res;
        !self.enabled
            || unresolved
            || (trial_merit.is_finite() && trial_merit <= self.reference + self.c1 * t * self.slope)
    }
}

/// The merit the line search uses and its slope along `du`: `(custom, phi(u), phi'(0))`. For
/// `0.5 |r|^2` with `J du = -r` the slope is `-|r|^2` (`res = |r|`); for a custom merit `phi`
/// with `grad phi = r` (an incremental potential) it is `r . du`, and if that is not a descent
/// direction (indefinite `J`) this iteration uses `0.5 |r|^2` instead.
fn armijo_slope(custom_merit: Option<f64>, res: f64, r: &[f64], du: &[f64]) -> (bool, f64, f64) {
    let r_sq = res * res;
    match custom_merit {
        Some(m) => {
            let s = dot(r, du);
            if s < 0.0 {
                (true, m, s)
            } else {
                (false, 0.5 * r_sq, -r_sq)
            }
        }
        None => (false, 0.5 * r_sq, -r_sq),
    }
}
