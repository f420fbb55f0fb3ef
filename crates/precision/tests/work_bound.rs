//! `sweep_bound` bounds from above what a sweep runs, part by part, and `SweepOptions::max_steps`
//! refuses a sweep over it before any run.
use timestep_integrators::{by_name, Integrator};
use timestep_precision::{
    run_step_bound, sweep, sweep_bound, PrecisionError, ReferenceOptions, SweepOptions, WorkBound,
};
use timestep_scenes::builtin;
use timestep_stability::MeasureOptions;

/// The steps of the part of `bound` whose name starts with `prefix`.
fn part(bound: &WorkBound, prefix: &str) -> f64 {
    bound
        .parts
        .iter()
        .find(|p| p.what.starts_with(prefix))
        .unwrap_or_else(|| panic!("no part {prefix:?} in {:?}", bound.parts))
        .steps
}

/// Steps of the reference's runs: its first, then one at half of every dt it checked.
fn reference_steps(t0: f64, t_end: f64, checks: &[(f64, f64)]) -> f64 {
    run_step_bound(t0, t_end, checks[0].0)
        + checks
            .iter()
            .map(|(dt, _)| run_step_bound(t0, t_end, dt / 2.0))
            .sum::<f64>()
}

#[test]
fn with_fixed_dts_and_every_halving_the_bound_is_the_work_exactly() {
    let scene = builtin("chain-4").unwrap();
    let methods: Vec<Box<dyn Integrator>> = ["symplectic-euler", "rk4"]
        .iter()
        .map(|m| by_name(m).unwrap())
        .collect();
    let opts = SweepOptions {
        t_end: Some(0.5),
        dts: Some(vec![1e-3, 5e-4, 2.5e-4]),
        repeats: 2,
        // A target no check meets: the reference takes all its halvings.
        reference: ReferenceOptions {
            tolerance: 1e-300,
            max_halvings: 2,
            ..ReferenceOptions::default()
        },
        ..SweepOptions::default()
    };
    let bound = sweep_bound(&scene, &methods, &opts).unwrap();
    let wp = sweep(&scene, &methods, &opts).unwrap();
    for m in &methods {
        let name = m.info().name;
        let points: Vec<_> = wp.method_points(name).collect();
        assert_eq!(points.len(), 3, "{name}: every dt measured");
        assert!(points
            .iter()
            .all(|p| !p.diverged && p.seconds < opts.slow_run));
        // Each point: one run for the error and `repeats` timed runs.
        let ran: f64 = points.iter().map(|p| 3.0 * p.steps as f64).sum();
        assert_eq!(
            ran,
            part(&bound, &format!("the sweep of {name} ")),
            "{name}"
        );
    }
    assert_eq!(wp.reference.checks.len(), 3, "every halving taken");
    let ran = reference_steps(scene.initial.t, 0.5, &wp.reference.checks);
    assert_eq!(ran, part(&bound, "the rk4 reference"));
    assert_eq!(
        bound.parts.len(),
        3,
        "no search with fixed dts: {:?}",
        bound.parts
    );
}

#[test]
fn the_bound_of_a_sweep_covers_every_run_it_makes() {
    let scene = builtin("chain-4").unwrap();
    let methods: Vec<Box<dyn Integrator>> = ["forward-euler", "symplectic-euler", "rk4"]
        .iter()
        .map(|m| by_name(m).unwrap())
        .collect();
    let opts = SweepOptions {
        t_end: Some(0.5),
        points: 3,
        repeats: 1,
        measure: MeasureOptions {
            periods: 20.0,
            ..MeasureOptions::default()
        },
        ..SweepOptions::default()
    };
    let bound = sweep_bound(&scene, &methods, &opts).unwrap();
    let wp = sweep(&scene, &methods, &opts).unwrap();
    for m in &methods {
        let name = m.info().name;
        // Every point: one run for the error and `repeats` timed runs at most.
        let ran: f64 = wp
            .method_points(name)
            .map(|p| (1 + opts.repeats) as f64 * p.steps as f64)
            .sum();
        assert!(ran > 0.0, "{name} ran no point");
        let bounded = part(&bound, &format!("the sweep of {name} "));
        assert!(ran <= bounded, "{name}: {ran} steps run, bound {bounded}");
    }
    let ran = reference_steps(scene.initial.t, 0.5, &wp.reference.checks);
    let bounded = part(&bound, "the rk4 reference");
    assert!(
        ran <= bounded,
        "reference: {ran} steps run, bound {bounded}"
    );

    // At the bound the sweep may go ahead; one step under it is refused, naming the largest part.
    let total = bound.total();
    assert!(bound.check("w", total as usize).is_ok());
    let largest = bound.largest().unwrap().clone();
    match bound.check("w", total as usize - 1) {
        Err(PrecisionError::TooManySteps {
            work,
            steps,
            largest: named,
            largest_steps,
            ..
        }) => {
            assert_eq!((work.as_str(), steps), ("w", total));
            assert_eq!((named, largest_steps), (largest.what, largest.steps));
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
    let tight = SweepOptions {
        max_steps: total as usize - 1,
        ..opts
    };
    match sweep(&scene, &methods, &tight) {
        Err(PrecisionError::TooManySteps { work, .. }) => {
            assert_eq!(work, "work-precision of chain-4")
        }
        other => panic!("expected TooManySteps before any run, got {other:?}"),
    }
}
