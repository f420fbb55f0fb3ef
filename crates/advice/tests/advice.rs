//! The advice of issue 13 on the standard scenes, and its bad input.
use timestep_advice::{
    advise, advise_with, substeps_for, AdviceError, AdviceOptions, LimitSource, Verdict,
};
use timestep_integrators::{by_name, embedded_pairs, registry, Integrator, MethodKind};
use timestep_scenes::builtin;
use timestep_stability::{analyse, check_run, horizon, predicted_dt, Limit};

mod common;
use common::{damping_power, stiff_spring, stiff_spring_cloth};

#[test]
fn the_stiff_spring_cloth_at_a_sixtieth_of_a_second_gets_an_implicit_method() {
    // docs/stability.md's stiff-spring cloth (k' = 5e5): symplectic Euler needs 155 substeps
    // per 1/60 s frame, which cost about 3x one linearized-backward-Euler step (docs/advice.md).
    let scene = stiff_spring_cloth(5e5);
    let advice = advise(&scene, &AdviceOptions::default()).unwrap();
    assert_eq!(advice.frame, 1.0 / 60.0);
    let best = advice.recommendation().expect("a recommendation");
    assert_eq!(best.kind, MethodKind::Implicit, "{:#?}", advice.candidates);
    // One step per frame, or XPBD (kind implicit, the only one with a finite measured limit:
    // 1.9e-3 s on cloth-16 though linear theory says "inf"; issue 22) at the substeps of that
    // limit. Any other implicit method at more than one step per frame fails.
    let limit = best.limit_used().value().unwrap_or(f64::INFINITY);
    if best.substeps > 1 {
        assert_eq!(best.method, "xpbd", "{best:?}");
        assert!(best.dt <= 0.9 * limit, "{best:?}");
    }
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
    // Every candidate predicted cheaper lost for a reason other than cost, or ties with the
    // recommendation (within the cost noise, the tie goes to the method earliest in the
    // registry, which may be the dearer one).
    for c in &advice.candidates {
        if c.cost_per_simulated_second < best.cost_per_simulated_second {
            assert!(!c.verdict.usable() || c.verdict == Verdict::Tie, "{c:?}");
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
fn implicit_midpoint_on_cloth_16_follows_its_measured_limit_not_the_prediction() {
    // Issue 22: linear theory calls implicit midpoint unconditionally stable, `dt-limit`
    // measures 1.2e-2 s on cloth-16 and `run --dt 1/60` diverges at step 57; the advice once
    // called it "predicted stable at the frame dt".
    let scene = builtin("cloth-16").unwrap();
    let options = AdviceOptions::default();
    let im = by_name("implicit-midpoint").unwrap();
    let advice = advise_with(&scene, &[im], &options).unwrap();
    let c = &advice.candidates[0];
    assert_eq!(c.stable_dt, Limit::Infinite, "{c:?}");
    assert_eq!(c.limit_source(), LimitSource::Measured, "{c:?}");
    let measured = c
        .measured_dt
        .and_then(|l| l.value())
        .expect("a finite measured limit");
    // dt-limit's classification run: unstable at the frame dt, stable at the measured dt.
    let mode = analyse(&scene).unwrap();
    let h = horizon(&scene, mode.omega_max, &options.measure);
    let im = by_name("implicit-midpoint").unwrap();
    let rise = options.measure.bounded_rise;
    let run_at = |dt: f64| check_run(&scene, im.as_ref(), dt, h, rise, &options.measure).unwrap();
    assert!(!run_at(options.frame).stable());
    assert!(run_at(measured).stable());
    // The substeps follow the measured limit: 2 per frame.
    let k = substeps_for(options.frame, Limit::Finite(measured), options.safety);
    assert_eq!(Some(c.substeps as f64), k, "{c:?}");
    assert_eq!(c.substeps, 2, "{c:?}");
    assert_eq!(c.verdict, Verdict::Recommended, "{c:?}");
    assert!(c.confirmation.as_ref().unwrap().stable, "{c:?}");
    let line = advice.recommendation_line();
    assert!(line.contains("measured stable dt"), "{line}");
    assert!(!line.contains("predicted stable"), "{line}");
}

#[test]
fn with_a_tolerance_every_usable_candidate_has_a_measured_error_within_it() {
    // Issue 22: at --tolerance 0.01 on cloth-16 linearized backward Euler was ranked second,
    // "costlier", though its error at 1/60 s is 0.1-1 m: it was never run against the reference.
    let scene = builtin("cloth-16").unwrap();
    let tolerance = 0.01;
    let options = AdviceOptions {
        tolerance: Some(tolerance),
        ..AdviceOptions::default()
    };
    let advice = advise(&scene, &options).unwrap();
    let check = advice.accuracy.as_ref().unwrap();
    let usable: Vec<_> = advice
        .candidates
        .iter()
        .filter(|c| c.verdict.usable())
        .collect();
    // Not vacuous: some method meets 0.01 m on cloth-16 (the recommendation among them).
    assert!(
        advice
            .recommendation()
            .is_some_and(|r| usable.iter().any(|c| c.method == r.method)),
        "no usable candidate: {:#?}",
        advice.candidates
    );
    for c in usable {
        let a = c
            .accuracy
            .unwrap_or_else(|| panic!("no accuracy run: {c:?}"));
        assert!(
            a.within && a.error + check.reference.check_difference <= tolerance,
            "{c:?}"
        );
    }
    let lbe = advice
        .candidates
        .iter()
        .find(|c| c.method == "linearized-backward-euler")
        .unwrap();
    let a = lbe
        .accuracy
        .expect("linearized backward Euler's accuracy run");
    assert!(a.error > tolerance, "{lbe:?}");
    assert!(!lbe.verdict.usable(), "{lbe:?}");
    assert!(
        lbe.why.contains(&format!("error {:.3e} m", a.error)),
        "{lbe:?}"
    );
}

#[test]
fn the_recommendation_states_its_numerical_energy_change_against_the_damping() {
    // Issue 22: linearized backward Euler at 1/60 s on cloth-16 takes 4.29 J where the
    // damping takes 0.036 J ("underwater cloth").
    let scene = builtin("cloth-16").unwrap();
    let lbe = by_name("linearized-backward-euler").unwrap();
    let advice = advise_with(&scene, &[lbe], &AdviceOptions::default()).unwrap();
    let c = advice.recommendation().expect("a recommendation");
    let e = c.energy.expect("the energy ledger of the recommendation");
    assert!((e.t_end - scene.t_end).abs() < 1e-12, "{e:?}");
    // Each term against its own quantity, from an own loop of the same run: the damping's
    // share against the trapezoid integral of the damping power (docs/scenes.md's dampers)
    // over the run's states, and numerical = E(T) - E(0) + damping from its first and last
    // energies (`numerical - damping = change` holds by construction and proves nothing).
    let mut stepper = by_name("linearized-backward-euler")
        .unwrap()
        .init(&scene.system)
        .unwrap();
    let mut state = scene.initial.clone();
    let mut power = damping_power(&scene, &state);
    let mut work = 0.0;
    let steps = (e.t_end / c.dt).round() as usize;
    for _ in 0..steps {
        stepper.step(&scene.system, &mut state, c.dt).unwrap();
        let next = damping_power(&scene, &state);
        work += 0.5 * c.dt * (power + next);
        power = next;
    }
    assert!(
        (e.damping_j + work).abs() <= 1e-6 * work.abs(),
        "{e:?}, damping work {work} J"
    );
    let system = &scene.system;
    let change = system.total_energy(&state) - system.total_energy(&scene.initial);
    assert!(
        (e.numerical_j - (change - work)).abs() <= 1e-6 * e.numerical_j.abs(),
        "{e:?}, change {change} J, damping work {work} J"
    );
    // Over-damped: the integrator takes more than ten times what the damping takes.
    assert!(
        e.numerical_j < 0.0 && -e.numerical_j > 10.0 * e.damping_j,
        "{e:?}"
    );
    let line = advice.recommendation_line();
    assert!(
        line.contains(&format!("{:+.3e} J", e.numerical_j)),
        "{line}"
    );
}

#[test]
fn every_method_of_the_registry_and_every_embedded_pair_is_a_candidate() {
    let scene = builtin("damped-oscillator").unwrap();
    let advice = advise(&scene, &AdviceOptions::default()).unwrap();
    let mut names: Vec<&str> = advice.candidates.iter().map(|c| c.method).collect();
    names.sort();
    let mut expected: Vec<&str> = registry().iter().map(|m| m.info().name).collect();
    expected.extend(embedded_pairs().iter().map(|m| m.info().name));
    expected.sort();
    assert_eq!(names, expected);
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

#[test]
fn with_a_tolerance_every_candidate_in_the_running_has_its_limit_measured() {
    // The limit searches run before any timing (side by side with `parallel`), so even the
    // candidates that lose on cost show a measured limit; the ones the prediction decides
    // (unstable at every dt) are not searched.
    let scene = builtin("oscillator").unwrap();
    let options = AdviceOptions {
        tolerance: Some(1e-3),
        ..AdviceOptions::default()
    };
    let advice = advise(&scene, &options).unwrap();
    let costed: Vec<_> = advice
        .candidates
        .iter()
        .filter(|c| c.cost_per_simulated_second.is_some())
        .collect();
    assert!(costed.len() >= 10, "{costed:#?}");
    for c in costed {
        assert!(c.measured_dt.is_some(), "{c:?}");
    }
    for name in ["forward-euler", "heun", "midpoint"] {
        let c = advice.candidates.iter().find(|c| c.method == name).unwrap();
        assert_eq!(c.verdict, Verdict::Unstable, "{c:?}");
        assert_eq!(c.measured_dt, None, "{c:?}");
        assert_eq!(c.limit_source(), LimitSource::Predicted, "{c:?}");
    }
}
