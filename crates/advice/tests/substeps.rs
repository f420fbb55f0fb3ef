//! The substep rule for every frame, limit and safety factor.
use proptest::prelude::*;
use timestep_advice::substeps_for;
use timestep_stability::Limit;

proptest! {
    /// `k = ceil(frame / (safety x limit))` is the fewest equal substeps whose dt stays within
    /// `safety x limit` (to the 1e-9 relative slack that keeps an exact ratio from rounding up).
    #[test]
    fn substeps_are_the_fewest_within_the_safe_limit(
        frame in 1e-4f64..10.0,
        limit in 1e-7f64..100.0,
        safety in 0.05f64..=1.0,
    ) {
        let k = substeps_for(frame, Limit::Finite(limit), safety).unwrap();
        prop_assert!(k >= 1.0 && k.fract() == 0.0);
        let safe = safety * limit;
        prop_assert!(frame / k <= safe * (1.0 + 1e-8), "dt {} above {}", frame / k, safe);
        if k > 1.0 {
            prop_assert!(frame / (k - 1.0) > safe, "{} substeps would do", k - 1.0);
        }
    }
}

#[test]
fn no_limit_is_one_step_and_a_zero_limit_is_no_candidate() {
    assert_eq!(substeps_for(1.0 / 60.0, Limit::Infinite, 0.9), Some(1.0));
    assert_eq!(substeps_for(1.0 / 60.0, Limit::Finite(0.0), 0.9), None);
    // An exact ratio does not round up: 1/60 s at a safe limit of 1/120 s is 2 substeps.
    assert_eq!(
        substeps_for(1.0 / 60.0, Limit::Finite(1.0 / 108.0), 0.9),
        Some(2.0)
    );
}
