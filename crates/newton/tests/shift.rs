//! Levenberg-Marquardt shift (`NewtonOptions::hessian_shift`): on a potential whose Hessian is
//! negative definite at the initial guess, plain Newton with backtracking crawls into a
//! non-root minimum of `|r|^2`, while the shifted iteration descends the potential to its
//! minimizer and meets the same tolerances.

use timestep_newton::*;

include!("common/counting_alloc.rs");

#[path = "common/double_well.rs"]
mod double_well;
use double_well::DoubleWell;

const N: usize = 8;

/// All unknowns inside the negative-curvature region (`J` negative definite).
fn start() -> Vec<f64> {
    (0..N).map(|i| 0.2 + 0.05 * i as f64).collect()
}

fn options(shift: bool) -> NewtonOptions {
    NewtonOptions {
        max_iters: 40,
        hessian_shift: shift,
        ..NewtonOptions::default()
    }
}

fn residual_norm(p: &mut DoubleWell, u: &[f64]) -> f64 {
    let mut r = vec![0.0; u.len()];
    p.residual(u, &mut r);
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn plain_newton_crawls_where_the_shifted_iteration_converges() {
    let mut p = DoubleWell::new(N, None);
    let u0 = start();
    for i in 0..N {
        assert!(p.hessian_diagonal(&u0, i) < -1.0, "J(u0) negative definite");
    }

    // Plain Newton: the direction is not a descent direction of phi, the line search falls
    // back to |r|^2, which has a non-root minimum in the well; the iteration wanders there
    // (residual between 1 and 11 for 20 iterations) before it escapes.
    let mut plain = NewtonSolver::new(&p, options(false)).unwrap();
    let mut u = u0.clone();
    let _ = plain.solve(&mut p, &mut u);
    let crawl = plain.report().clone();
    assert!(crawl.iterations >= 20, "{} iterations", crawl.iterations);
    assert!(crawl.residual_history[..20].iter().all(|&r| r > 0.5));

    // Shifted: converges to the minimizer of phi in a handful of iterations.
    let mut shifted = NewtonSolver::new(&p, options(true)).unwrap();
    let mut u = u0.clone();
    let report = shifted.solve(&mut p, &mut u).unwrap().clone();
    assert_eq!(report.termination, Termination::Converged);
    assert!(
        2 * report.iterations <= crawl.iterations,
        "{} against {} iterations",
        report.iterations,
        crawl.iterations
    );
    assert!(2 * report.factorizations <= crawl.factorizations);
    assert!(report.shift_raises >= 1, "the indefinite start raised mu");
    let opts = options(true);
    let tol = opts.abs_tol.max(opts.rel_tol * report.initial_residual());
    assert!(residual_norm(&mut p, &u) <= tol);
    for i in 0..N {
        // The uncoupled root; coupling vanishes at the symmetric solution u_i = const.
        assert!(
            (u[i] + 1.769_292_354_238_631).abs() < 1e-9,
            "u[{i}] = {}",
            u[i]
        );
        assert!(p.hessian_diagonal(&u, i) > 0.0, "a minimizer, not a saddle");
    }
}

#[test]
fn a_problem_metric_is_used_and_converges_to_the_same_minimizer() {
    let metric: Vec<f64> = (0..N).map(|i| 1.0 + 0.5 * i as f64).collect();
    let mut p = DoubleWell::new(N, Some(metric));
    let mut s = NewtonSolver::new(&p, options(true)).unwrap();
    let mut u = start();
    let report = s.solve(&mut p, &mut u).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    for ui in &u {
        assert!((ui + 1.769_292_354_238_631).abs() < 1e-9);
    }
}

#[test]
fn without_a_potential_merit_the_shift_changes_no_bit() {
    let run = |shift: bool| {
        let mut p = DoubleWell::new(N, None);
        p.potential_merit = false;
        let mut s = NewtonSolver::new(&p, options(shift)).unwrap();
        let mut u = start();
        let ok = s.solve(&mut p, &mut u).is_ok();
        (
            ok,
            s.report().clone(),
            u.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        )
    };
    let (plain, shifted) = (run(false), run(true));
    assert_eq!(plain, shifted);
    assert_eq!(shifted.1.shift_raises, 0);
}

#[test]
fn the_shift_is_deterministic() {
    // Same input, same bits (mu is carried from solve to solve the same way each run).
    let run = || {
        let mut p = DoubleWell::new(N, None);
        let mut s = NewtonSolver::new(&p, options(true)).unwrap();
        let mut out = Vec::new();
        for k in 0..3 {
            let mut u: Vec<f64> = start().iter().map(|x| x + 0.01 * k as f64).collect();
            s.solve(&mut p, &mut u).unwrap();
            out.extend(u.iter().map(|x| x.to_bits()));
        }
        out
    };
    assert_eq!(run(), run());
}

#[test]
fn shifted_solves_do_not_allocate_after_warm_up() {
    for reuse in [JacobianReuse::Never, JacobianReuse::WithinSolve] {
        let mut p = DoubleWell::new(N, Some(vec![1.0; N]));
        let opts = NewtonOptions {
            reuse,
            ..options(true)
        };
        let mut s = NewtonSolver::new(&p, opts).unwrap();
        let u0 = start();
        let mut u = u0.clone();
        s.solve(&mut p, &mut u).unwrap();
        let (count, raises) = allocations(|| {
            let mut raises = 0;
            for k in 0..3 {
                u.copy_from_slice(&u0);
                u[0] += 0.01 * k as f64;
                raises += s.solve(&mut p, &mut u).unwrap().shift_raises;
            }
            raises
        });
        assert_eq!(count, 0, "{reuse:?}");
        assert!(raises > 0, "the shifted path ran ({reuse:?})");
    }
}
