//! The advice of issue 13 on the standard scenes, and its bad input.
use timestep_advice::{advise, advise_with, substeps_for, AdviceError, AdviceOptions, Verdict};
use timestep_integrators::{by_name, MethodKind};
use timestep_scenes::builtin;
use timestep_stability::{analyse, predicted_dt};

mod common;
use common::{stiff_spring, stiff_spring_cloth};

#[test]
fn the_stiff_spring_cloth_at_a_sixtieth_of_a_second_gets_an_implicit_method() {
    // docs/stability.md's stiff-spring cloth (k' = 5e5): symplectic Euler needs 155 substeps
    // per 1/60 s frame, which cost about 3x one linearized-backward-Euler step (docs/advice.md).
    let scene = stiff_spring_cloth(5e5);
    let advice = advise(&scene, &AdviceOptions::default()).unwrap();
    assert_eq!(advice.frame, 1.0 / 60.0);
    let best = advice.recommendation().expect("a recommendation");
    assert_eq!(best.kind, MethodKind::Implicit, "{:#?}", advice.candidates);
    assert_eq!(best.substeps, 1, "{best:?}");
    assert_eq!(advice.limiting_springs[0], stiff_spring(&scene));
    let se = advice
        .candidates
        .iter()
        .find(|c| c.method == "symplectic-euler")
        .unwrap();
    assert!(se.substeps > 100, "{se:?}");
    assert_eq!(se.verdict, Verdict::TooManySubsteps, "{se:?}");
}

#[test]
fn a_much_stiffer_spring_in_the_cloth_gets_an_implicit_method() {
    // At k' = 5e6 the substeps grow by sqrt(10) and an implicit method wins by far.
    let scene = stiff_spring_cloth(5e6);
    let advice = advise(&scene, &AdviceOptions::default()).unwrap();
    let best = advice.recommendation().expect("a recommendation");
    assert_eq!(best.kind, MethodKind::Implicit, "{:#?}", advice.candidates);
    let se = advice
        .candidates
        .iter()
        .find(|c| c.method == "symplectic-euler")
        .unwrap();
    assert!(se.substeps > 400, "{se:?}");
    assert_eq!(se.verdict, Verdict::TooManySubsteps, "{se:?}");
}

#[test]
fn the_stiff_spring_of_the_stability_doc_is_named_and_multiplies_the_substeps() {
    let plain = advise(&builtin("cloth-16").unwrap(), &AdviceOptions::default()).unwrap();
    let scene = stiff_spring_cloth(5e5);
    let advice = advise(&scene, &AdviceOptions::default()).unwrap();
    assert_eq!(advice.limiting_springs[0], stiff_spring(&scene));
    let substeps = |a: &timestep_advice::Advice| {
        a.candidates
            .iter()
            .find(|c| c.method == "symplectic-euler")
            .unwrap()
            .substeps
    };
    // docs/stability.md: the stiff spring's own mode cuts the limit about 4x.
    assert!(
        substeps(&advice) > 3 * substeps(&plain),
        "{} vs {}",
        substeps(&advice),
        substeps(&plain)
    );
}

#[test]
fn a_tight_tolerance_on_the_oscillator_gets_a_high_order_explicit_method() {
    let scene = builtin("oscillator").unwrap();
    let tolerance = 1e-6;
    let options = AdviceOptions {
        tolerance: Some(tolerance),
        ..AdviceOptions::default()
    };
    let advice = advise(&scene, &options).unwrap();
    let best = advice.recommendation().expect("a recommendation");
    assert_eq!(best.kind, MethodKind::Explicit, "{:#?}", advice.candidates);
    assert!(best.order >= 4, "{best:?}");
    // Its measured error against the reference, and the known answer x1 = cos t, both hold.
    let a = best.accuracy.expect("an accuracy run");
    assert!(a.within && a.error <= tolerance, "{a:?}");
    // Every candidate predicted cheaper lost for a reason other than cost.
    for c in &advice.candidates {
        if c.cost_per_simulated_second < best.cost_per_simulated_second {
            assert!(!c.verdict.usable(), "{c:?}");
        }
    }
    // Symplectic Euler (order 1) misses by orders of magnitude; no dissipation on |R| = 1.
    let se = advice
        .candidates
        .iter()
        .find(|c| c.method == "symplectic-euler")
        .unwrap();
    assert_eq!(se.verdict, Verdict::TooInaccurate, "{se:?}");
    assert!(se.accuracy.unwrap().error > 100.0 * tolerance, "{se:?}");
    // Backward Euler damps the oscillator numerically: at a loose enough tolerance for the
    // others, only it (and BDF2) fall short as dissipative.
    let be = by_name("backward-euler").unwrap();
    let loose = AdviceOptions {
        tolerance: Some(1e-3),
        ..AdviceOptions::default()
    };
    let only_be = advise_with(&scene, &[be], &loose).unwrap();
    assert_eq!(
        only_be.candidates[0].verdict,
        Verdict::TooDissipative,
        "{:?}",
        only_be.candidates[0]
    );
    assert!(only_be.recommendation().is_none());
}

#[test]
fn explicit_substeps_follow_the_predicted_limit() {
    let scene = builtin("cloth-16").unwrap();
    let mode = analyse(&scene).unwrap();
    let se = by_name("symplectic-euler").unwrap();
    let limit = predicted_dt(se.as_ref(), mode.omega_max, mode.zeta).unwrap();
    let frame = 1.0 / 60.0;
    let options = AdviceOptions {
        confirm: false,
        ..AdviceOptions::default()
    };
    let advice = advise_with(&scene, &[se], &options).unwrap();
    let c = &advice.candidates[0];
    let k = (frame / (0.9 * limit.value().unwrap())).ceil() as usize;
    assert_eq!(c.substeps, k);
    assert_eq!(substeps_for(frame, limit, 0.9), Some(k as f64));
    // The step is the largest of the frame's equal steps within 0.9 x the limit.
    assert!(c.dt <= 0.9 * limit.value().unwrap());
    assert!(frame / (k - 1) as f64 > 0.9 * limit.value().unwrap());
    assert_eq!(c.verdict, Verdict::Recommended);
    assert!(c.confirmation.is_none());
}

#[test]
fn a_method_predicted_stable_but_unstable_at_the_frame_gets_substeps() {
    // docs/stability.md: implicit midpoint measures 1.194e-2 s on cloth-16 though linear
    // theory calls it unconditionally stable; at 1/60 s its check run fails, at 1/120 s not.
    let scene = builtin("cloth-16").unwrap();
    let im = by_name("implicit-midpoint").unwrap();
    let advice = advise_with(&scene, &[im], &AdviceOptions::default()).unwrap();
    let c = &advice.candidates[0];
    assert_eq!(c.verdict, Verdict::Recommended, "{c:?}");
    assert_eq!(c.substeps, 2, "{c:?}");
    assert!(c.why.contains("unstable at 1 substep"), "{c:?}");
    assert!(c.confirmation.as_ref().unwrap().stable);
}

#[test]
fn bad_frames_and_tolerances_are_typed_errors() {
    let scene = builtin("oscillator").unwrap();
    for frame in [0.0, -1.0 / 60.0, f64::NAN, f64::INFINITY] {
        let options = AdviceOptions {
            frame,
            ..AdviceOptions::default()
        };
        match advise(&scene, &options) {
            Err(AdviceError::InvalidFrame { value }) => {
                assert!(value.to_bits() == frame.to_bits(), "{value} vs {frame}")
            }
            other => panic!("frame {frame}: {other:?}"),
        }
    }
    for tolerance in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let options = AdviceOptions {
            tolerance: Some(tolerance),
            ..AdviceOptions::default()
        };
        let err = advise(&scene, &options).unwrap_err();
        assert!(
            matches!(err, AdviceError::InvalidTolerance { value } if value.to_bits() == tolerance.to_bits()),
            "{err:?}"
        );
        assert!(err
            .to_string()
            .starts_with("tolerance must be a finite number > 0 m"));
    }
    let options = AdviceOptions {
        safety: 1.5,
        ..AdviceOptions::default()
    };
    assert_eq!(
        advise(&scene, &options).unwrap_err().to_string(),
        "safety must be in (0, 1], got 1.5"
    );
}
