//! The substep rule for every frame, limit and safety factor.
use proptest::prelude::*;
use timestep_advice::substeps_for;
use timestep_stability::Limit;

mod common;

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

/// docs/advice.md, "How the advice is made": a candidate needing more than `max_substeps`
/// (1000 by default) is too-many-substeps at once, without a cost; at the limit it is costed.
#[test]
fn more_substeps_than_max_substeps_is_too_many_at_once_without_a_cost() {
    use timestep_advice::{advise_with, AdviceOptions, Verdict};
    use timestep_integrators::by_name;
    let se = || vec![by_name("symplectic-euler").unwrap()];
    // The stiff-spring cloth at k' = 5e7: symplectic Euler needs well over 1000 substeps a
    // frame (155 at 5e5, docs/advice.md; more as the stiff spring's mode speeds up).
    let scene = common::stiff_spring_cloth(5e7);
    let advice = advise_with(&scene, &se(), &AdviceOptions::default()).unwrap();
    let c = &advice.candidates[0];
    assert!(c.substeps > 1000, "{c:?}");
    assert_eq!(c.verdict, Verdict::TooManySubsteps, "{c:?}");
    assert_eq!(c.cost_per_simulated_second, None, "{c:?}");
    assert!(c.why.ends_with("more than the 1000 allowed"), "{c:?}");
    // With the limit at exactly its substeps, the same candidate is run and costed.
    let options = AdviceOptions {
        max_substeps: c.substeps,
        ..AdviceOptions::default()
    };
    let advice = advise_with(&scene, &se(), &options).unwrap();
    let costed = &advice.candidates[0];
    assert_eq!(costed.substeps, c.substeps);
    assert!(costed.cost_per_simulated_second.is_some(), "{costed:?}");
}

/// docs/advice.md: on cloth-16 XPBD's limit (in its default, coloured order) is measured
/// (linear theory says none), 1.534e-3 s stable, which gives it 13 substeps a 1/60 s frame.
#[test]
fn xpbd_on_cloth_16_gets_thirteen_substeps_from_its_measured_limit() {
    use timestep_advice::{advise_with, AdviceOptions, LimitSource};
    let scene = timestep_scenes::builtin("cloth-16").unwrap();
    let xpbd = vec![timestep_integrators::by_name("xpbd").unwrap()];
    let advice = advise_with(&scene, &xpbd, &AdviceOptions::default()).unwrap();
    let c = &advice.candidates[0];
    assert_eq!(c.limit_source(), LimitSource::Measured, "{c:?}");
    let limit = c.limit_used().value().unwrap();
    assert!((limit / 1.534e-3 - 1.0).abs() < 0.01, "{c:?}");
    assert_eq!(c.substeps, 13, "{c:?}");
}
