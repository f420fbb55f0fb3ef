//! Modified Newton (`LinearSolverChoice::Direct`, `Mixed`) and lagged factorizations (`Lagged`) against
//! full Newton on the standard scenes: every accepted step of backward Euler, BDF2 and
//! implicit midpoint meets the Newton tolerance (checked on the stage equation itself, one
//! solve at a time from full Newton's state), states agree with full Newton's, and a sharp
//! change of the matrix (springs stiffened mid-run) is refreshed, counted and still converges.
use timestep_integrators::{
    implicit_newton_options, BackwardEuler, Bdf2, ImplicitMidpoint, ImplicitOptions, Integrator,
    LinearSolverChoice, Stepper,
};
use timestep_model::{State, System};
use timestep_scenes::{builtin, cloth, GeneratorOverrides};

const DT: f64 = 1.0 / 60.0;
const REUSE: [LinearSolverChoice; 3] = [
    LinearSolverChoice::Direct,
    LinearSolverChoice::Mixed,
    LinearSolverChoice::Lagged,
];

fn options(linear_solver: LinearSolverChoice) -> ImplicitOptions {
    ImplicitOptions {
        linear_solver,
        ..ImplicitOptions::default()
    }
}

/// The stage equation of each Newton method, `M (w - v_hat) - a F(x_hat + b w, c w + v_off,
/// t_s) = 0` for the new velocity `w` (the steppers' own form, `src/implicit/newton_methods.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    BackwardEuler,
    ImplicitMidpoint,
    /// BDF2 with the history `(x_{n-1}, v_{n-1})` one step of the same size back.
    Bdf2,
}

/// `|r|` of `stage` on the free coordinates at the step's result `s1` (`|r1|`) and at the
/// initial guess `w = v0` (`|r0|`), for a step of `h` from `s0` (`prev`: BDF2's history).
fn stage_residuals(
    system: &System,
    stage: Stage,
    (prev, s0, s1): (&State, &State, &State),
    h: f64,
) -> (f64, f64) {
    let dof = system.dof();
    let (mut x_hat, mut v_hat, mut v_off) = (s0.x.clone(), s0.v.clone(), vec![0.0; dof]);
    let (a, b, c, t) = match stage {
        Stage::BackwardEuler => (h, h, 1.0, s0.t + h),
        Stage::ImplicitMidpoint => {
            for k in 0..dof {
                x_hat[k] += 0.25 * h * s0.v[k];
                v_off[k] = 0.5 * s0.v[k];
            }
            (h, 0.25 * h, 0.5, s0.t + 0.5 * h)
        }
        Stage::Bdf2 => {
            for k in 0..dof {
                x_hat[k] = (4.0 * s0.x[k] - prev.x[k]) / 3.0;
                v_hat[k] = (4.0 * s0.v[k] - prev.v[k]) / 3.0;
            }
            let g = 2.0 * h / 3.0;
            (g, g, 1.0, s0.t + h)
        }
    };
    let norm_at = |w: &[f64]| {
        let x: Vec<f64> = (0..dof).map(|k| x_hat[k] + b * w[k]).collect();
        let v: Vec<f64> = (0..dof).map(|k| c * w[k] + v_off[k]).collect();
        let mut f = vec![0.0; dof];
        system.forces_at(&x, &v, t, &mut f);
        let m = system.particles().masses();
        (0..dof)
            .filter(|&k| !system.particles().is_pinned(k / 3))
            .map(|k| (m[k / 3] * (w[k] - v_hat[k]) - a * f[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    (norm_at(&s1.v), norm_at(&s0.v))
}

/// `|r|` of backward Euler's stage equation at `s1` and at `v1 = v0`, for a step from `s0`.
fn backward_euler_residuals(system: &System, s0: &State, s1: &State, h: f64) -> (f64, f64) {
    stage_residuals(system, Stage::BackwardEuler, (s0, s0, s1), h)
}

/// The Newton tolerance the implicit methods accept: `|r| <= abs_tol` or `|r| <= rel_tol |r0|`.
fn newton_tolerance(r0: f64) -> f64 {
    let o = implicit_newton_options();
    o.abs_tol.max(o.rel_tol * r0)
}

/// The smallest particle mass (kg): `J >= M` bounds `|dw|` by `|r| / m_min`.
fn min_mass(system: &System) -> f64 {
    system
        .particles()
        .masses()
        .iter()
        .copied()
        .fold(f64::MAX, f64::min)
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn modified_and_lagged_newton_meet_full_newtons_tolerance_on_standard_scenes() {
    for (name, steps) in [("pendulum", 60), ("chain-16", 30), ("cloth-16", 12)] {
        let sc = builtin(name).unwrap();
        let system = &sc.system;
        let m_min = min_mass(system);
        let full = BackwardEuler {
            options: options(LinearSolverChoice::FullNewton),
        };
        let mut reference = full.init(system).unwrap();
        let mut reusing: Vec<Box<dyn Stepper>> = REUSE
            .iter()
            .map(|&l| {
                BackwardEuler {
                    options: options(l),
                }
                .init(system)
                .unwrap()
            })
            .collect();
        let mut state = sc.initial.clone();
        for _ in 0..steps {
            let mut expect = state.clone();
            reference.step(system, &mut expect, DT).unwrap();
            let (r1, r0) = backward_euler_residuals(system, &state, &expect, DT);
            let tol = newton_tolerance(r0);
            assert!(
                r1 <= tol * (1.0 + 1e-6),
                "{name} full Newton: |r| {r1:e} > {tol:e}"
            );
            for (stepper, l) in reusing.iter_mut().zip(REUSE) {
                let mut s = state.clone();
                stepper.step(system, &mut s, DT).unwrap();
                let (r1, _) = backward_euler_residuals(system, &state, &s, DT);
                assert!(
                    r1 <= tol * (1.0 + 1e-6),
                    "{name} {l:?}: |r| {r1:e} > {tol:e}"
                );
                // Both residuals are within tol and J >= M on these scenes up to compressed
                // springs, so |dv| <= 2 tol / m_min (with a factor 4 for J's indefinite part).
                let dv = max_abs_diff(&s.v, &expect.v);
                assert!(dv <= 8.0 * tol / m_min, "{name} {l:?}: |dv| {dv:e}");
            }
            state = expect;
        }
        let factorizations = |s: &dyn Stepper| s.stats().factorizations;
        for (stepper, l) in reusing.iter().zip(REUSE) {
            assert!(
                factorizations(stepper.as_ref()) < factorizations(reference.as_ref()),
                "{name} {l:?}: {} factorizations against full Newton's {}",
                factorizations(stepper.as_ref()),
                factorizations(reference.as_ref())
            );
            let st = stepper.stats();
            assert!(st.linear_iterations >= st.newton_iterations, "{name} {l:?}");
        }
    }
}

/// A stepper of `stage`'s method with `linear_solver`.
fn stage_stepper(
    system: &System,
    stage: Stage,
    linear_solver: LinearSolverChoice,
) -> Box<dyn Stepper> {
    let options = options(linear_solver);
    match stage {
        Stage::BackwardEuler => BackwardEuler { options }.init(system),
        Stage::ImplicitMidpoint => ImplicitMidpoint { options }.init(system),
        Stage::Bdf2 => Bdf2 { options }.init(system),
    }
    .unwrap()
}

#[test]
fn modified_newton_meets_full_newtons_tolerance_for_bdf2_and_implicit_midpoint() {
    // Each step starts every stepper from full Newton's state (and, for BDF2, its history
    // through `set_previous`), so the comparison is one solve at a time, as for backward Euler.
    for (name, steps) in [("pendulum", 60), ("chain-16", 30), ("cloth-16", 12)] {
        let sc = builtin(name).unwrap();
        let system = &sc.system;
        let m_min = min_mass(system);
        for (stage, h) in [(Stage::Bdf2, DT), (Stage::ImplicitMidpoint, 0.5 * DT)] {
            let mut reference = stage_stepper(system, stage, LinearSolverChoice::FullNewton);
            let mut reusing: Vec<Box<dyn Stepper>> = REUSE
                .iter()
                .map(|&l| stage_stepper(system, stage, l))
                .collect();
            let (mut prev, mut state) = (sc.initial.clone(), sc.initial.clone());
            let mut checked = 0;
            for n in 0..steps {
                // BDF2's first step is a backward Euler step (no history yet).
                let step_stage = if stage == Stage::Bdf2 && n == 0 {
                    Stage::BackwardEuler
                } else {
                    stage
                };
                if n > 0 {
                    for s in std::iter::once(&mut reference).chain(reusing.iter_mut()) {
                        s.set_previous(&prev, h);
                    }
                }
                let mut expect = state.clone();
                let report = reference.step(system, &mut expect, h).unwrap();
                let tol_of = |s1: &State| {
                    let (r1, r0) = stage_residuals(system, step_stage, (&prev, &state, s1), h);
                    (r1, newton_tolerance(r0))
                };
                // A halved step is two solves: the one-solve equation does not hold for it.
                let whole = report.rejected_steps == 0;
                if whole {
                    let (r1, tol) = tol_of(&expect);
                    assert!(
                        r1 <= tol * (1.0 + 1e-6),
                        "{name} {stage:?} full Newton, step {n}: |r| {r1:e} > {tol:e}"
                    );
                }
                for (stepper, l) in reusing.iter_mut().zip(REUSE) {
                    let mut s = state.clone();
                    let report = stepper.step(system, &mut s, h).unwrap();
                    if !whole || report.rejected_steps > 0 {
                        continue;
                    }
                    let (r1, tol) = tol_of(&s);
                    assert!(
                        r1 <= tol * (1.0 + 1e-6),
                        "{name} {stage:?} {l:?}, step {n}: |r| {r1:e} > {tol:e}"
                    );
                    // Two solutions of one equation, each within tol, with J >= M up to the
                    // compressed springs: |dw| <= 2 tol / m_min, with a margin of 4.
                    let dv = max_abs_diff(&s.v, &expect.v);
                    assert!(
                        dv <= 8.0 * tol / m_min,
                        "{name} {stage:?} {l:?}, step {n}: |dv| {dv:e}"
                    );
                    checked += 1;
                }
                prev = std::mem::replace(&mut state, expect);
            }
            // Halvings are rare: nearly every step was compared.
            assert!(
                checked >= REUSE.len() * (steps - 2),
                "{name} {stage:?}: only {checked} comparisons"
            );
        }
    }
}

#[test]
fn implicit_midpoint_and_bdf2_with_reuse_agree_with_full_newton() {
    let sc = builtin("chain-16").unwrap();
    let system = &sc.system;
    let tol = implicit_newton_options().abs_tol;
    let m = 1.0 / 16.0;
    for method in ["implicit-midpoint", "bdf2"] {
        let make = |l: LinearSolverChoice| -> Box<dyn Integrator> {
            match method {
                "bdf2" => Box::new(Bdf2 {
                    options: options(l),
                }),
                _ => Box::new(ImplicitMidpoint {
                    options: options(l),
                }),
            }
        };
        let run = |l: LinearSolverChoice| {
            let mut stepper = make(l).init(system).unwrap();
            let mut s = sc.initial.clone();
            for _ in 0..30 {
                stepper.step(system, &mut s, DT).unwrap();
            }
            (s, stepper.stats())
        };
        let (expect, full_stats) = run(LinearSolverChoice::FullNewton);
        for l in REUSE {
            let (s, stats) = run(l);
            // 30 steps, each solved to a momentum residual of ~abs_tol..rel_tol |r0|: the
            // trajectories stay within the accumulated solve error, far below the motion.
            let dv = max_abs_diff(&s.v, &expect.v);
            assert!(
                dv <= 1e-6,
                "{method} {l:?}: |dv| {dv:e} (tol {tol:e}, m {m})"
            );
            assert!(max_abs_diff(&s.x, &expect.x) <= 1e-7, "{method} {l:?}");
            assert!(
                stats.factorizations < full_stats.factorizations,
                "{method} {l:?}"
            );
        }
    }
}

#[test]
fn stiffening_the_springs_mid_run_is_refreshed_counted_and_meets_the_tolerance() {
    let soft = cloth(16, &GeneratorOverrides::default()).unwrap().system;
    let stiff = cloth(
        16,
        &GeneratorOverrides {
            k: Some(5e5),
            ..GeneratorOverrides::default()
        },
    )
    .unwrap()
    .system;
    let start = builtin("cloth-16").unwrap().initial;
    for l in REUSE {
        let method = BackwardEuler {
            options: options(l),
        };
        // The same stepper history until the switch, then soft (control) or stiff springs.
        let run = |after: &System| {
            let mut stepper = method.init(&soft).unwrap();
            let mut s = start.clone();
            for _ in 0..6 {
                stepper.step(&soft, &mut s, DT).unwrap();
            }
            let before = stepper.stats().refactorizations;
            let s0 = s.clone();
            stepper.step(after, &mut s, DT).unwrap();
            (stepper.stats().refactorizations - before, s0, s)
        };
        let (control, _, _) = run(&soft);
        let (switched, s0, s1) = run(&stiff);
        assert!(
            switched > control,
            "{l:?}: {switched} refreshes after stiffening, {control} without"
        );
        let (r1, r0) = backward_euler_residuals(&stiff, &s0, &s1, DT);
        let tol = newton_tolerance(r0);
        assert!(r1 <= tol * (1.0 + 1e-6), "{l:?}: |r| {r1:e} > {tol:e}");
    }
}

#[test]
fn a_changed_step_size_refreshes_a_lagged_factorization_before_its_first_iteration() {
    // After the coefficient refresh a lagged step starts from a fresh factorization, exactly
    // like modified Newton's: from the same state the two steps agree bit for bit.
    let sc = builtin("chain-16").unwrap();
    let system = &sc.system;
    let mut lagged = BackwardEuler {
        options: options(LinearSolverChoice::Lagged),
    }
    .init(system)
    .unwrap();
    let mut direct = BackwardEuler {
        options: options(LinearSolverChoice::Direct),
    }
    .init(system)
    .unwrap();
    let mut state = sc.initial.clone();
    for _ in 0..5 {
        lagged.step(system, &mut state, DT).unwrap();
    }
    let before = lagged.stats();
    let (mut a, mut b) = (state.clone(), state);
    lagged.step(system, &mut a, 0.25 * DT).unwrap();
    direct.step(system, &mut b, 0.25 * DT).unwrap();
    assert_eq!(a, b);
    assert!(lagged.stats().refactorizations > before.refactorizations);
}
