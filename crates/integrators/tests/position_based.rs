//! XPBD and projective dynamics against what they are known to equal: backward Euler's map on
//! a linear spring, and (projective dynamics) the Newton backward Euler step as its fixed point.
mod common;

use common::oscillator;
use timestep_integrators::{
    by_name_configured, Acceleration, BackwardEuler, ImplicitOptions, Integrator, IntegratorError,
    LinearSolverChoice, MethodSettings, NewtonOptions, ProjectiveDynamics, Xpbd,
};
use timestep_model::{State, System};
use timestep_scenes::{builtin, cloth, GeneratorOverrides};

/// Backward Euler on `x'' = -(k/m) x`: `x' = (x + h v) / (1 + h^2 k/m)`, `v' = (x' - x) / h`.
fn backward_euler_map(k: f64, m: f64, h: f64, x: f64, v: f64) -> (f64, f64) {
    let x1 = (x + h * v) / (1.0 + h * h * k / m);
    (x1, (x1 - x) / h)
}

fn step_oscillator(method: &dyn Integrator, k: f64, m: f64, h: f64, x: f64, v: f64) -> (f64, f64) {
    let (system, _) = oscillator(k, 0.0, m);
    let mut state = State::new(
        vec![0.0, 0.0, 0.0, x, 0.0, 0.0],
        vec![0.0, 0.0, 0.0, v, 0.0, 0.0],
    )
    .unwrap();
    method
        .init(&system)
        .unwrap()
        .step(&system, &mut state, h)
        .unwrap();
    assert_eq!(&state.x[..3], &[0.0; 3], "the pinned particle moved");
    (state.x[3], state.v[3])
}

#[test]
fn one_xpbd_pass_on_a_linear_spring_is_backward_eulers_map() {
    for (k, m, h, x, v) in [
        (1.0, 1.0, 0.1, 1.0, 0.0),
        (1.0, 1.0, 0.5, 0.3, -2.0),
        (50.0, 0.25, 0.02, -0.7, 3.0),
        (1e4, 2.0, 1.0, 1.0, 1.0),
    ] {
        let (x1, v1) = step_oscillator(&Xpbd::default(), k, m, h, x, v);
        let (xe, ve) = backward_euler_map(k, m, h, x, v);
        assert!(
            (x1 - xe).abs() <= 1e-14 * xe.abs().max(1.0),
            "k {k} m {m} h {h}: x {x1} vs {xe}"
        );
        assert!(
            (v1 - ve).abs() <= 1e-12 * ve.abs().max(1.0),
            "k {k} m {m} h {h}: v {v1} vs {ve}"
        );
    }
}

#[test]
fn projective_dynamics_on_a_linear_spring_is_backward_eulers_map_in_one_iteration() {
    for accelerate in Acceleration::ALL {
        let pd = ProjectiveDynamics {
            iterations: 1,
            accelerate,
        };
        for (k, m, h, x, v) in [(1.0, 1.0, 0.1, 1.0, 0.0), (50.0, 0.25, 0.02, -0.7, 3.0)] {
            let (x1, v1) = step_oscillator(&pd, k, m, h, x, v);
            let (xe, ve) = backward_euler_map(k, m, h, x, v);
            assert!((x1 - xe).abs() <= 1e-13, "{accelerate:?}: x {x1} vs {xe}");
            assert!((v1 - ve).abs() <= 1e-11, "{accelerate:?}: v {v1} vs {ve}");
        }
    }
}

/// docs/methods.md, Chebyshev: the radius is measured from 20 plain iterations and is 0 when
/// they have converged, as on a linear spring (`L = 0`), where one iteration is exact and the
/// measured ratio is 0/0. With `rho = 0` every weight is 1 and the semi-iteration stays on
/// backward Euler's map; a radius above 0 would overshoot at its second iteration
/// (`w_2 = 2 / (2 - rho^2) > 1`) and still be ~1e-9 away after 10, and a NaN one would give
/// NaN. (The clamp's upper end, 0.999, is not reached by any scene measured here.)
#[test]
fn chebyshev_on_a_linear_spring_measures_radius_zero_and_stays_on_backward_eulers_map() {
    let pd = ProjectiveDynamics {
        iterations: 10,
        accelerate: Acceleration::Chebyshev,
    };
    for (k, m, h, x, v) in [(1.0, 1.0, 0.1, 1.0, 0.0), (50.0, 0.25, 0.02, -0.7, 3.0)] {
        let (x1, v1) = step_oscillator(&pd, k, m, h, x, v);
        let (xe, ve) = backward_euler_map(k, m, h, x, v);
        assert!((x1 - xe).abs() <= 1e-13, "x {x1} vs {xe}");
        assert!((v1 - ve).abs() <= 1e-11, "v {v1} vs {ve}");
    }
}

/// One Newton backward Euler step, converged far below the tolerances compared here.
fn newton_step(system: &System, state: &State, h: f64) -> State {
    let defaults = ImplicitOptions::default();
    let method = BackwardEuler {
        options: ImplicitOptions {
            newton: NewtonOptions {
                abs_tol: 1e-11,
                rel_tol: 1e-13,
                max_iters: 100,
                ..defaults.newton
            },
            linear_solver: LinearSolverChoice::FullNewton,
            ..defaults
        },
    };
    let mut out = state.clone();
    let report = method
        .init(system)
        .unwrap()
        .step(system, &mut out, h)
        .unwrap();
    assert_eq!(
        report.rejected_steps, 0,
        "the Newton step was split: {report:?}"
    );
    out
}

fn max_distance(a: &State, b: &State) -> f64 {
    a.x.iter()
        .zip(&b.x)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// A state of `scene` after a few Newton steps, so springs are stretched and moving.
fn moving_state(system: &System, initial: &State, h: f64) -> State {
    let mut state = initial.clone();
    for _ in 0..3 {
        state = newton_step(system, &state, h);
    }
    state
}

fn pd_step(pd: ProjectiveDynamics, system: &System, state: &State, h: f64) -> State {
    let mut out = state.clone();
    pd.init(system).unwrap().step(system, &mut out, h).unwrap();
    out
}

#[test]
fn projective_dynamics_converges_to_the_newton_backward_euler_step_on_cloth_8() {
    let scene = builtin("cloth-8").unwrap();
    let h = 1.0 / 60.0;
    let start = moving_state(&scene.system, &scene.initial, h);
    let newton = newton_step(&scene.system, &start, h);
    let mut distances = Vec::new();
    for iterations in [5, 20, 100, 500, 20_000] {
        let pd = ProjectiveDynamics {
            iterations,
            accelerate: Acceleration::None,
        };
        distances.push(max_distance(
            &pd_step(pd, &scene.system, &start, h),
            &newton,
        ));
    }
    eprintln!(
        "cloth-8 distance to the Newton step by iterations 5/20/100/500/20000: {distances:?}"
    );
    for pair in distances.windows(2) {
        assert!(pair[1] < pair[0], "distance did not fall: {distances:?}");
    }
    assert!(distances[4] < 1e-8, "{distances:?}");
}

#[test]
fn chebyshev_gets_closer_than_plain_iterations_in_as_many() {
    let scene = builtin("cloth-8").unwrap();
    let h = 1.0 / 60.0;
    let start = moving_state(&scene.system, &scene.initial, h);
    let newton = newton_step(&scene.system, &start, h);
    for iterations in [20, 100] {
        let distance = |accelerate| {
            let pd = ProjectiveDynamics {
                iterations,
                accelerate,
            };
            max_distance(&pd_step(pd, &scene.system, &start, h), &newton)
        };
        let (plain, chebyshev) = (
            distance(Acceleration::None),
            distance(Acceleration::Chebyshev),
        );
        eprintln!("{iterations} iterations: plain {plain:e}, chebyshev {chebyshev:e}");
        assert!(
            chebyshev < 0.9 * plain,
            "{iterations}: {chebyshev} vs {plain}"
        );
    }
}

#[test]
fn lbfgs_reaches_the_newton_backward_euler_step_on_an_undamped_cloth() {
    let overrides = GeneratorOverrides {
        c: Some(0.0),
        ..GeneratorOverrides::default()
    };
    let scene = cloth(8, &overrides).unwrap();
    let h = 1.0 / 60.0;
    let start = moving_state(&scene.system, &scene.initial, h);
    let newton = newton_step(&scene.system, &start, h);
    // 200 iterations reach 9e-7 m, 400 reach 2e-9 m; then the line search finds no
    // decrease above round-off and stops.
    let pd = ProjectiveDynamics {
        iterations: 400,
        accelerate: Acceleration::Lbfgs,
    };
    let distance = max_distance(&pd_step(pd, &scene.system, &start, h), &newton);
    let few = ProjectiveDynamics {
        iterations: 5,
        accelerate: Acceleration::Lbfgs,
    };
    let few_distance = max_distance(&pd_step(few, &scene.system, &start, h), &newton);
    eprintln!(
        "undamped cloth-8, L-BFGS distance to Newton: 5 it {few_distance:e}, 400 it {distance:e}"
    );
    assert!(distance < 1e-8, "{distance}");
    assert!(few_distance > distance);
}

#[test]
fn xpbd_error_falls_with_substeps_on_cloth_8() {
    let scene = builtin("cloth-8").unwrap();
    let t_end = 0.25;
    let run = |method: &dyn Integrator, dt: f64| {
        let mut stepper = method.init(&scene.system).unwrap();
        let mut state = scene.initial.clone();
        let steps = (t_end / dt).round() as usize;
        for _ in 0..steps {
            stepper.step(&scene.system, &mut state, dt).unwrap();
        }
        state
    };
    let reference = run(
        by_name_configured("rk4", &MethodSettings::default())
            .unwrap()
            .as_ref(),
        1.0 / 15360.0,
    );
    let errors: Vec<f64> = [10.0, 20.0, 40.0, 80.0]
        .iter()
        .map(|substeps| max_distance(&run(&Xpbd::default(), 1.0 / (60.0 * substeps)), &reference))
        .collect();
    eprintln!("cloth-8 xpbd error at 0.25 s, 10/20/40/80 substeps: {errors:?}");
    for pair in errors.windows(2) {
        // First order: about half per doubling; at least a third less.
        assert!(pair[1] < 0.67 * pair[0], "{errors:?}");
    }
}

#[test]
fn zero_iterations_and_misplaced_options_are_refused() {
    let settings = |iterations, accelerate| MethodSettings {
        iterations,
        accelerate,
        ..MethodSettings::default()
    };
    for name in ["xpbd", "projective-dynamics"] {
        let err = by_name_configured(name, &settings(Some(0), None)).err();
        assert!(
            matches!(err, Some(IntegratorError::ZeroIterations { .. })),
            "{name}: {err:?}"
        );
    }
    let err = by_name_configured("rk4", &settings(Some(3), None)).err();
    assert!(
        matches!(err, Some(IntegratorError::NoIterations { .. })),
        "{err:?}"
    );
    let err = by_name_configured("xpbd", &settings(None, Some(Acceleration::Lbfgs))).err();
    assert!(
        matches!(err, Some(IntegratorError::NoAcceleration { .. })),
        "{err:?}"
    );
    let (system, _) = oscillator(1.0, 0.0, 1.0);
    assert!(Xpbd {
        iterations: 0,
        ..Xpbd::default()
    }
    .init(&system)
    .is_err());
    let pd = by_name_configured(
        "projective-dynamics",
        &settings(Some(7), Some(Acceleration::None)),
    )
    .unwrap();
    assert_eq!(
        (pd.iterations(), pd.acceleration()),
        (Some(7), Some(Acceleration::None))
    );
}
